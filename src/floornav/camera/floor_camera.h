// The calibrated camera-to-floor model of paper §2: what every pixel that sees the floor says
// about where that floor point is relative to the robot.
//
//   pixel ~ H_image_floor * [x_F, y_F, 1]^T       (the paper's M with z = 0, phase 1)
//   p_base = T_base_floor * p_F                     (the paper's T, eq. 5, phase 2)
//
// Convention: H_image_floor is scaled so that floor points in front of the camera have w > 0.
// Then a pixel back-projects to a floor point exactly when H^-1 * [u, v, 1] has w > 0; other
// pixels lie on or above the horizon.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"

namespace floornav::camera {

// Optional lens model (OpenCV / ROS ost.yaml layout). When present, pixels are undistorted
// with it before the homography, and projected floor points are distorted after it.
struct LensModel {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  std::vector<double> distortion;  // k1, k2, p1, p2[, k3] (plumb_bob)
};

struct FloorCamera {
  int width_px = 0;
  int height_px = 0;
  Eigen::Matrix3d H_image_floor = Eigen::Matrix3d::Identity();  // floor frame F -> pixel
  Eigen::Matrix3d H_floor_image = Eigen::Matrix3d::Identity();  // its inverse (eq. 8)
  Pose2 T_base_floor;  // phase 2: alpha = yaw_rad, (dx, dy) = (x, y)
  std::optional<LensModel> lens;
};

// Builds a FloorCamera from a homography (any scale and sign) and T_base_floor; fixes the sign
// convention above using the image centre bottom, which always sees the floor. Errors:
// kInvalidArgument for a singular or non-finite H or non-positive sizes.
Expected<FloorCamera> MakeFloorCamera(int width_px, int height_px,
                                      const Eigen::Matrix3d& H_image_floor,
                                      const Pose2& T_base_floor);

// Eq. 8: pixel (u right, v down, pixel centres at integers) to the floor point in base_link.
// nullopt when the pixel is on or above the horizon.
std::optional<Point2> PixelToBase(const FloorCamera& camera, Point2 pixel);
// Eq. 7: floor point in base_link to pixel. nullopt when the point is behind the camera.
// The pixel may lie outside the image; callers check bounds.
std::optional<Point2> BaseToPixel(const FloorCamera& camera, Point2 p_base);

// Pixel to the floor frame F of phase 1 (H^-1 only, no T). nullopt above the horizon.
std::optional<Point2> PixelToFloor(const FloorCamera& camera, Point2 pixel);

// The lens model applied to one pixel: raw (distorted) pixel to the ideal pinhole pixel, and
// back. Undistortion iterates (as OpenCV's undistortPoints does); both are identity-free
// of the image size.
Point2 UndistortPixel(const LensModel& lens, Point2 pixel);
Point2 DistortPixel(const LensModel& lens, Point2 pixel);

// DistortPixel with the lens's constants read once, for loops over many pixels (the floor
// odometry's patch sampling); the same arithmetic, the same results.
struct LensDistortion {
  explicit LensDistortion(const LensModel& lens);
  Point2 operator()(Point2 pixel) const {
    const double y = (pixel.y - cy) / fy;
    const double x = (pixel.x - cx - skew * y) / fx;
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
    return {fx * xd + skew * yd + cx, fy * yd + cy};
  }
  double fx, fy, cx, cy, skew;
  double k1, k2, k3, p1, p2;  // plumb_bob; missing coefficients are 0
};

// The 3x3 matrix A with p_base ~ A * [u, v, 1] (T_base_floor folded into H^-1), for pixels
// already undistorted. w > 0 exactly for pixels below the horizon.
Eigen::Matrix3d BaseFromPixelMatrix(const FloorCamera& camera);

}  // namespace floornav::camera
