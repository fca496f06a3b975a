// Camera files: the calibration result as documented YAML (docs/calibration.md), and lens
// intrinsics imported from a ROS ost.yaml or an OpenCV FileStorage file.
//
//   floornav_camera_version: 1
//   date: 2026-12-13T23:40:00Z
//   image_width: 768
//   image_height: 512
//   target: {type: square, size_m: 0.21}
//   H_image_floor: [9 numbers, row-major]      # floor frame F -> pixel
//   H_floor_image: [9 numbers, row-major]      # its inverse (eq. 8)
//   floor_to_base: {alpha_rad: ..., dx_m: ..., dy_m: ...}   # absent in a floor-only file
//   phase1: {images: 6, segment_rms_mm: ..., ...}
//   phase2: {views: 6, spread_rms_mm: ..., ...}             # absent in a floor-only file
//   intrinsics: {camera_matrix: {rows: 3, cols: 3, data: [...]}, distortion_model: plumb_bob,
//                distortion_coefficients: {rows: 1, cols: 5, data: [...]}}   # optional
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "floornav/camera/floor_camera.h"
#include "floornav/camera/target.h"
#include "floornav/core/error.h"

namespace floornav::camera {

struct Phase1Summary {
  int images = 0;
  double segment_rms_mm = 0;
  double segment_max_mm = 0;
  double reprojection_rms_px = 0;
  double reprojection_max_px = 0;
};

struct Phase2Summary {
  int views = 0;
  double spread_rms_mm = 0;
  double spread_max_mm = 0;
  double rotation_span_deg = 0;
  double alpha_sigma_deg = 0;
  double dx_sigma_mm = 0;
  double dy_sigma_mm = 0;
};

struct CameraFile {
  FloorCamera camera;
  TargetDescription target;
  // false for a floor file (phase 1 only): camera.T_base_floor is then the identity.
  bool has_floor_to_base = false;
  std::optional<Phase1Summary> phase1;
  std::optional<Phase2Summary> phase2;
  std::string date;  // ISO 8601 UTC, set by the caller
};

struct CameraFileOptions {
  // The bottom part of the image the robot relies on (segmentation reference patch, nearest
  // floor): the horizon must not cross it. A fraction of the image height.
  double floor_region_fraction = 0.25;
};

template <class V>
void VisitFields(CameraFileOptions& o, V& v) {
  v("floor_region_fraction", o.floor_region_fraction);
}
Expected<void> Validate(const CameraFileOptions& o);

// Limits (docs/limits.md): image_width and image_height 1..limits::kMaxImageSidePx each and
// at most kMaxImagePixels together; floor_to_base within kMaxCoordinateM.
// Checks what a loaded file must satisfy (also run before saving): positive size, finite
// invertible H, horizon above the bottom floor region, finite T, valid intrinsics.
Expected<void> ValidateCameraFile(const CameraFile& file, const CameraFileOptions& options = {});

std::string CameraFileToYaml(const CameraFile& file);
// `source` names the file in errors ("camera.yaml: H_image_floor: ...").
Expected<CameraFile> CameraFileFromYaml(const std::string& text, std::string_view source,
                                        const CameraFileOptions& options = {});
// Validates, then writes atomically.
Expected<void> SaveCameraFile(const std::string& path, const CameraFile& file,
                              const CameraFileOptions& options = {});
Expected<CameraFile> LoadCameraFile(const std::string& path, const CameraFileOptions& options = {});

struct Intrinsics {
  LensModel lens;
  int width_px = 0;  // 0 when the file does not say
  int height_px = 0;
};

// Reads camera_matrix + distortion_coefficients from a ROS camera_info YAML (ost.yaml) or an
// OpenCV FileStorage YAML/XML (keys camera_matrix/cameraMatrix/K/M1 and
// distortion_coefficients/distCoeffs/D/D1). Errors: kNotFound, kParse with the key at fault.
Expected<Intrinsics> LoadIntrinsics(const std::string& path);
// The same from the file's text (`path` names it in errors).
Expected<Intrinsics> ParseIntrinsics(const std::string& text, const std::string& path);

}  // namespace floornav::camera
