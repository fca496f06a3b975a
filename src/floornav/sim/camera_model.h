// The simulated camera: a pinhole (the paper's K, with skew) mounted on the robot, plus the
// image-formation effects the renderer applies (exposure, blur, sensor noise, optional lens
// distortion). TrueFloorCamera gives the exact floor model of that camera: the ground truth
// a calibration must be compared against.
//
// Frames: base_link x forward, y left, z up (z = 0 is the floor). Camera optical frame: x right,
// y down, z along the optical axis. Image: u right, v down, pixel centres at integers.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "floornav/camera/floor_camera.h"
#include "floornav/core/config.h"
#include "floornav/core/geometry.h"
#include "floornav/robot/robot_model.h"

namespace floornav::sim {

// K = [fx skew cx; 0 fy cy; 0 0 1]. Defaults: the paper's 768x512 with a 65 degree horizontal
// field of view, principal point at the image centre.
struct CameraIntrinsics {
  int width_px = 768;
  int height_px = 512;
  double fx_px = 600.0;
  double fy_px = 600.0;
  double cx_px = 383.5;
  double cy_px = 255.5;
  double skew = 0.0;
};
Expected<void> Validate(const CameraIntrinsics& k);

// Where the camera sits on base_link: the robot model's (robot/robot_model.h).
using robot::CameraMount;

struct SimCameraOptions {
  CameraIntrinsics intrinsics;
  CameraMount mount;
  // OpenCV plumb_bob coefficients k1, k2, p1, p2[, k3]; empty = no distortion. When set, the
  // image is rendered through the distorted lens exactly (rays from undistorted pixels).
  std::vector<double> distortion;
  double exposure = 1.0;       // multiplies the scene brightness before 8-bit quantisation
  double blur_sigma_px = 0.6;  // Gaussian blur of the optics; 0 = none
  double noise_sigma = 2.0;    // sensor noise, standard deviation in 8-bit levels; 0 = none
  double max_range_m = 30.0;   // hits beyond this horizontal distance are "beyond"
  std::uint64_t seed = 1;      // the noise pattern; same seed + pose + time -> same image
};
Expected<void> Validate(const SimCameraOptions& o);

template <class V>
void VisitFields(CameraIntrinsics& k, V& v) {
  v("width_px", k.width_px);
  v("height_px", k.height_px);
  v("fx_px", k.fx_px);
  v("fy_px", k.fy_px);
  v("cx_px", k.cx_px);
  v("cy_px", k.cy_px);
  v("skew", k.skew);
}
template <class V>
void VisitFields(SimCameraOptions& o, V& v) {
  v("intrinsics", o.intrinsics);
  v("mount", o.mount);
  v("distortion", o.distortion);
  v("exposure", o.exposure);
  v("blur_sigma_px", o.blur_sigma_px);
  v("noise_sigma", o.noise_sigma);
  v("max_range_m", o.max_range_m);
  v("seed", o.seed);
}

// Loads SimCameraOptions from a YAML file (unknown keys rejected).
Expected<SimCameraOptions> LoadSimCameraOptions(const std::string& path);

Eigen::Matrix3d CameraMatrix(const CameraIntrinsics& k);
// Rotation taking camera-optical-frame vectors to base_link, and the optical centre in base.
Eigen::Matrix3d R_base_camera(const CameraMount& m);
Eigen::Vector3d CameraCenterInBase(const CameraMount& m);

// The exact floor camera of the simulated pinhole, floor frame F = base_link (T_base_floor is
// the identity): pixel ~ H_image_floor [x_base, y_base, 1]. With distortion, `lens` holds K and
// the coefficients and H maps to undistorted pixels (the FloorCamera convention).
camera::FloorCamera TrueFloorCamera(const SimCameraOptions& options);

// Projects a 3D point in base_link to a pixel through the full model (distortion included).
// nullopt when the point is behind the camera.
std::optional<Point2> ProjectBaseToPixel(const SimCameraOptions& options,
                                         const Eigen::Vector3d& p_base);

}  // namespace floornav::sim
