#include "floornav/camera/floor_camera.h"

#include <Eigen/LU>
#include <cmath>

namespace floornav::camera {

namespace {
bool AllFinite(const Eigen::Matrix3d& m) { return m.allFinite(); }

}  // namespace

// Lens undistortion by fixed-point iteration (the same scheme as OpenCV's undistortPoints).
Point2 UndistortPixel(const LensModel& lens, Point2 pixel) {
  const double fx = lens.K(0, 0), fy = lens.K(1, 1), cx = lens.K(0, 2), cy = lens.K(1, 2);
  const double skew = lens.K(0, 1);
  const auto& d = lens.distortion;
  const double k1 = d.size() > 0 ? d[0] : 0, k2 = d.size() > 1 ? d[1] : 0;
  const double p1 = d.size() > 2 ? d[2] : 0, p2 = d.size() > 3 ? d[3] : 0;
  const double k3 = d.size() > 4 ? d[4] : 0;
  const double yd = (pixel.y - cy) / fy;
  const double xd = (pixel.x - cx - skew * yd) / fx;
  double x = xd, y = yd;
  for (int i = 0; i < 20; ++i) {
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    const double dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
    x = (xd - dx) / radial;
    y = (yd - dy) / radial;
  }
  return {fx * x + skew * y + cx, fy * y + cy};
}

LensDistortion::LensDistortion(const LensModel& lens)
    : fx(lens.K(0, 0)), fy(lens.K(1, 1)), cx(lens.K(0, 2)), cy(lens.K(1, 2)), skew(lens.K(0, 1)) {
  const auto& d = lens.distortion;
  k1 = d.size() > 0 ? d[0] : 0, k2 = d.size() > 1 ? d[1] : 0;
  p1 = d.size() > 2 ? d[2] : 0, p2 = d.size() > 3 ? d[3] : 0;
  k3 = d.size() > 4 ? d[4] : 0;
}

Point2 DistortPixel(const LensModel& lens, Point2 pixel) { return LensDistortion(lens)(pixel); }

Expected<FloorCamera> MakeFloorCamera(int width_px, int height_px,
                                      const Eigen::Matrix3d& H_image_floor,
                                      const Pose2& T_base_floor) {
  if (width_px <= 0 || height_px <= 0) {
    return MakeError(ErrorCode::kInvalidArgument, "image size must be positive, got {}x{}",
                     width_px, height_px);
  }
  if (!AllFinite(H_image_floor) || !IsFinite(T_base_floor)) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "homography or floor-to-robot transform is not finite");
  }
  const double det = H_image_floor.determinant();
  const double scale = H_image_floor.norm();
  if (!(std::abs(det) > 1e-12 * scale * scale * scale)) {
    return MakeError(ErrorCode::kInvalidArgument, "homography is singular (det {:.3g})", det);
  }
  FloorCamera camera;
  camera.width_px = width_px;
  camera.height_px = height_px;
  camera.T_base_floor = T_base_floor;
  Eigen::Matrix3d H = H_image_floor / scale;
  Eigen::Matrix3d H_inv = H.inverse();
  // The bottom-centre pixel sees the floor: make its back-projection have w > 0.
  const Eigen::Vector3d probe = H_inv * Eigen::Vector3d(0.5 * (width_px - 1), height_px - 1, 1);
  if (probe.z() < 0) {
    H = -H;
    H_inv = -H_inv;
  }
  camera.H_image_floor = H;
  camera.H_floor_image = H_inv;
  return camera;
}

std::optional<Point2> PixelToBase(const FloorCamera& camera, Point2 pixel) {
  if (camera.lens) pixel = UndistortPixel(*camera.lens, pixel);
  const Eigen::Vector3d f = camera.H_floor_image * Eigen::Vector3d(pixel.x, pixel.y, 1.0);
  if (!(f.z() > 1e-12)) return std::nullopt;
  return camera.T_base_floor * Point2{f.x() / f.z(), f.y() / f.z()};
}

std::optional<Point2> PixelToFloor(const FloorCamera& camera, Point2 pixel) {
  if (camera.lens) pixel = UndistortPixel(*camera.lens, pixel);
  const Eigen::Vector3d f = camera.H_floor_image * Eigen::Vector3d(pixel.x, pixel.y, 1.0);
  if (!(f.z() > 1e-12)) return std::nullopt;
  return Point2{f.x() / f.z(), f.y() / f.z()};
}

Eigen::Matrix3d BaseFromPixelMatrix(const FloorCamera& camera) {
  const double c = std::cos(camera.T_base_floor.yaw_rad);
  const double s = std::sin(camera.T_base_floor.yaw_rad);
  Eigen::Matrix3d T;
  T << c, -s, camera.T_base_floor.x, s, c, camera.T_base_floor.y, 0, 0, 1;
  return T * camera.H_floor_image;
}

std::optional<Point2> BaseToPixel(const FloorCamera& camera, Point2 p_base) {
  const Point2 p_floor = Inverse(camera.T_base_floor) * p_base;
  const Eigen::Vector3d q = camera.H_image_floor * Eigen::Vector3d(p_floor.x, p_floor.y, 1.0);
  if (!(q.z() > 1e-12)) return std::nullopt;
  Point2 pixel{q.x() / q.z(), q.y() / q.z()};
  if (camera.lens) pixel = DistortPixel(*camera.lens, pixel);
  return pixel;
}

}  // namespace floornav::camera
