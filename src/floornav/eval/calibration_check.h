// A fitted camera against the simulator's exact one (what a real robot cannot do): floor points
// ahead of the robot, and the floor frame's pose on the robot for the square's corner labelling.
#pragma once

#include <vector>

#include "floornav/camera/floor_camera.h"
#include "floornav/core/geometry.h"
#include "floornav/sim/world.h"

namespace floornav::eval {

struct TruthCheck {
  double median_error_m = 0;  // floor points up to 3 m ahead, fitted vs true camera
  double max_error_m = 0;
  int points = 0;
  Pose2 true_T_base_floor;  // for the detected labelling of the first view
  double alpha_error_deg = 0;
  double dx_error_mm = 0;
  double dy_error_mm = 0;
};

// `true_pose0`: the robot's true pose at the first view; `detected0`: the square's corners as
// the detector labelled them in that view (the fitted floor frame starts at corner 0, x towards
// corner 1).
TruthCheck CheckAgainstTruth(const camera::FloorCamera& fitted, const camera::FloorCamera& truth,
                             const Pose2& true_pose0, const sim::FloorSquare& square,
                             const std::vector<Point2>& detected0);

}  // namespace floornav::eval
