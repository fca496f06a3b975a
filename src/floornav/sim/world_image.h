// A top-down picture of a world: floor, walls, furniture (table tops outlined, legs filled),
// people, goals with their names, the robot's footprint and the floor area its camera sees.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "floornav/core/geometry.h"
#include "floornav/robot/robot_model.h"
#include "floornav/sim/camera_model.h"
#include "floornav/sim/world.h"

namespace floornav::sim {

struct WorldImageOptions {
  double pixels_per_m = 40.0;
  std::optional<Pose2> robot;              // default: world.start
  robot::Footprint footprint;              // the robot drawn at `robot`
  double time_s = 0.0;                     // people positions
  std::optional<SimCameraOptions> camera;  // draws the camera's floor view when set
  std::vector<Point2> path;                // drawn as a polyline (e.g. a recorded trajectory)
};

// BGR image, x to the right, y up (first row = top = bounds_max.y).
cv::Mat DrawWorld(const World& world, const WorldImageOptions& options);

}  // namespace floornav::sim
