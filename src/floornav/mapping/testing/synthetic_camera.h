// Test-only: an ideal pinhole camera on the robot looking ahead and down at the floor, and
// floor masks drawn from simple worlds through it.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <opencv2/core.hpp>

#include "floornav/camera/floor_camera.h"
#include "floornav/core/check.h"

namespace floornav::mapping::testing {

// Camera at height_m above base_link's origin (plus forward offset), pitched down by pitch_rad,
// focal length f_px, principal point at the image centre.
inline camera::FloorCamera MakePinholeFloorCamera(int width = 768, int height = 512,
                                                  double height_m = 1.0, double pitch_rad = 0.6,
                                                  double f_px = 500, double forward_m = 0.0) {
  const double c = std::cos(pitch_rad), s = std::sin(pitch_rad);
  Eigen::Matrix3d R;  // rows: camera x (right), y (down), z (optical axis) in base_link
  R << 0, -1, 0, -s, 0, -c, c, 0, -s;
  Eigen::Matrix3d K;
  K << f_px, 0, (width - 1) / 2.0, 0, f_px, (height - 1) / 2.0, 0, 0, 1;
  // p_cam = R * ([X, Y, 0] - [forward, 0, h]) = R * [X, Y, 1] with the third column
  // -R * [forward, 0, h].
  Eigen::Matrix3d P;
  P.col(0) = R.col(0);
  P.col(1) = R.col(1);
  P.col(2) = -R * Eigen::Vector3d(forward_m, 0, height_m);
  auto cam = camera::MakeFloorCamera(width, height, K * P, Pose2{});
  FLOORNAV_CHECK(cam.has_value());
  return *cam;
}

// A mask where a pixel is floor when `is_floor(p_base)` holds at its floor point (pixels above
// the horizon are not floor). Obstacles here are infinitely tall: any pixel whose floor point
// lies past the first obstacle along its column is also not floor.
inline cv::Mat MaskFromFloorPredicate(const camera::FloorCamera& cam,
                                      const std::function<bool(Point2)>& is_floor) {
  cv::Mat mask(cam.height_px, cam.width_px, CV_8UC1, cv::Scalar(0));
  for (int u = 0; u < cam.width_px; ++u) {
    for (int v = cam.height_px - 1; v >= 0; --v) {
      const auto p = camera::PixelToBase(cam, {static_cast<double>(u), static_cast<double>(v)});
      if (!p || !is_floor(*p)) break;  // the foot: everything above is the obstacle
      mask.at<std::uint8_t>(v, u) = 255;
    }
  }
  return mask;
}

}  // namespace floornav::mapping::testing
