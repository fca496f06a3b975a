# floornav camera file: see docs/calibration.md
floornav_camera_version: 1
date: 2026-12-14T00:40:00Z
image_width: 768
image_height: 512
target: {type: square, size_m: 0.21}
H_image_floor: [0.0, -1000.0, 384.0, -1000.0, 0.0, 900.0, 0.0, 0.0, 1.0]
H_floor_image: [-0.0, -0.001, 0.9, -0.001, -0.0, 0.384, -0.0, -0.0, 1.0]
