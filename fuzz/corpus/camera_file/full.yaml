# floornav camera file: see docs/calibration.md
floornav_camera_version: 1
date: 2026-12-14T00:40:00Z
image_width: 768
image_height: 512
target: {type: square, size_m: 0.21}
H_image_floor: [0.0, -1000.0, 384.0, -1000.0, 0.0, 900.0, 0.0, 0.0, 1.0]
H_floor_image: [-0.0, -0.001, 0.9, -0.001, -0.0, 0.384, -0.0, -0.0, 1.0]
floor_to_base: {alpha_rad: 0.05, dx_m: 0.12, dy_m: -0.01}
phase1: {images: 6, segment_rms_mm: 1.2, segment_max_mm: 2.5, reprojection_rms_px: 0.4, reprojection_max_px: 0.9}
phase2: {views: 6, spread_rms_mm: 3.1, spread_max_mm: 5.0, rotation_span_deg: 120, alpha_sigma_deg: 0.2, dx_sigma_mm: 1, dy_sigma_mm: 1}
intrinsics:
  camera_matrix: {rows: 3, cols: 3, data: [700, 0, 384, 0, 700, 256, 0, 0, 1]}
  distortion_model: plumb_bob
  distortion_coefficients: {rows: 1, cols: 5, data: [-0.2, 0.05, 0, 0, 0]}
