// Test-only: a synthetic pinhole camera on a robot looking at a textured floor with a white
// square (or chessboard), rendered exactly (procedural texture, supersampled edges), so tests
// and benchmarks can check the calibration against the true homography.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "floornav/core/geometry.h"

namespace floornav::camera::testing {

struct SyntheticMount {
  int width_px = 768;
  int height_px = 512;
  double focal_px = 520.0;
  double height_m = 0.60;   // camera above the floor
  double pitch_deg = 35.0;  // optical axis below the horizontal
  double roll_deg = 0.0;
  Point2 position_base{0.12, 0.01};  // camera (x, y) in base_link
  double yaw_deg = 1.5;              // camera heading relative to base_link x
};

// Floor point in base_link (x, y, z = 0) -> pixel.
Eigen::Matrix3d TrueHImageBase(const SyntheticMount& mount);

struct FloorScene {
  std::vector<Pose2> squares;  // poses (in base_link) of white squares: vertex 0 at the pose
  double side_m = 0.21;
  // A chessboard instead (cols x rows inner corners, side_m squares), at chessboard_pose.
  bool chessboard = false;
  int cols = 0, rows = 0;
  Pose2 chessboard_pose;
  double noise_sigma = 2.0;      // grey levels, Gaussian
  double light_gradient = 0.35;  // relative brightness change across the image
  double texture = 25.0;         // floor texture amplitude, grey levels
  bool dirt = false;             // a few grey spots on the square
  std::uint64_t seed = 1;
};

// 8-bit BGR image of the scene seen through H_image_base (floor base_link -> pixel).
cv::Mat RenderFloor(const Eigen::Matrix3d& H_image_base, int width_px, int height_px,
                    const FloorScene& scene);

// Pixel of a base_link floor point.
Point2 ProjectBase(const Eigen::Matrix3d& H_image_base, Point2 p_base);

}  // namespace floornav::camera::testing
