#include "floornav/sim/camera_model.h"

#include <Eigen/Dense>
#include <cmath>

#include "floornav/core/check.h"

namespace floornav::sim {

Expected<void> Validate(const CameraIntrinsics& k) {
  if (k.width_px < 8 || k.height_px < 8 || k.width_px > 8192 || k.height_px > 8192)
    return MakeError(ErrorCode::kConfig, "image size must be 8..8192 pixels");
  if (!(k.fx_px > 0) || !(k.fy_px > 0))
    return MakeError(ErrorCode::kConfig, "fx_px and fy_px must be > 0");
  return {};
}

Expected<void> Validate(const SimCameraOptions& o) {
  if (!o.distortion.empty() && o.distortion.size() != 4 && o.distortion.size() != 5)
    return MakeError(ErrorCode::kConfig,
                     "distortion must have 4 or 5 coefficients (k1 k2 p1 p2 [k3])");
  if (!(o.exposure > 0)) return MakeError(ErrorCode::kConfig, "exposure must be > 0");
  if (o.blur_sigma_px < 0 || o.blur_sigma_px > 20)
    return MakeError(ErrorCode::kConfig, "blur_sigma_px must be 0..20");
  if (o.noise_sigma < 0 || o.noise_sigma > 100)
    return MakeError(ErrorCode::kConfig, "noise_sigma must be 0..100");
  if (!(o.max_range_m > 0)) return MakeError(ErrorCode::kConfig, "max_range_m must be > 0");
  return {};
}

Expected<SimCameraOptions> LoadSimCameraOptions(const std::string& path) {
  return config::LoadConfig<SimCameraOptions>(path);
}

Eigen::Matrix3d CameraMatrix(const CameraIntrinsics& k) {
  Eigen::Matrix3d K;
  K << k.fx_px, k.skew, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1;
  return K;
}

Eigen::Matrix3d R_base_camera(const CameraMount& m) {
  const double cp = std::cos(m.pitch_rad), sp = std::sin(m.pitch_rad);
  const double cy = std::cos(m.yaw_rad), sy = std::sin(m.yaw_rad);
  const Eigen::Vector3d z(cp * cy, cp * sy, -sp);
  const Eigen::Vector3d x(sy, -cy, 0);
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return R;
}

Eigen::Vector3d CameraCenterInBase(const CameraMount& m) { return {m.x_m, m.y_m, m.height_m}; }

camera::FloorCamera TrueFloorCamera(const SimCameraOptions& options) {
  const Eigen::Matrix3d K = CameraMatrix(options.intrinsics);
  const Eigen::Matrix3d R_cb = R_base_camera(options.mount).transpose();
  const Eigen::Vector3d t = -R_cb * CameraCenterInBase(options.mount);
  Eigen::Matrix3d P;
  P.col(0) = R_cb.col(0);
  P.col(1) = R_cb.col(1);
  P.col(2) = t;
  const Eigen::Matrix3d H = K * P;
  auto cam = camera::MakeFloorCamera(options.intrinsics.width_px, options.intrinsics.height_px, H,
                                     Pose2{});
  FLOORNAV_CHECK_MSG(cam.has_value(), "the simulated camera sees no floor");
  if (!options.distortion.empty()) {
    camera::LensModel lens;
    lens.K = K;
    lens.distortion = options.distortion;
    cam->lens = lens;
  }
  return *cam;
}

std::optional<Point2> ProjectBaseToPixel(const SimCameraOptions& options,
                                         const Eigen::Vector3d& p_base) {
  const Eigen::Vector3d pc =
      R_base_camera(options.mount).transpose() * (p_base - CameraCenterInBase(options.mount));
  if (pc.z() <= 1e-9) return std::nullopt;
  double x = pc.x() / pc.z(), y = pc.y() / pc.z();
  const auto& d = options.distortion;
  if (!d.empty()) {
    const double k1 = d[0], k2 = d[1], p1 = d[2], p2 = d[3], k3 = d.size() > 4 ? d[4] : 0.0;
    const double r2 = x * x + y * y;
    const double radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
    const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
    x = xd;
    y = yd;
  }
  const auto& k = options.intrinsics;
  return Point2{k.fx_px * x + k.skew * y + k.cx_px, k.fy_px * y + k.cy_px};
}

}  // namespace floornav::sim
