// Map pictures in the style of the paper's Fig. 5: free / obstacle / unknown cells, optionally
// the true and estimated trajectories, the current path, goals and the robot.
//
// The picture is BGR, first row at the top of the map (as the ROS image), `scale` pixels per
// cell. Drawing in the map frame: a point p_map lands at pixel
//   u = (p.x - origin.x) / res * scale,  v = (height - (p.y - origin.y) / res) * scale.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/mapping/vote_grid.h"

namespace floornav::mapping {

struct MapDrawing {
  std::vector<Pose2> true_trajectory;       // green
  std::vector<Pose2> estimated_trajectory;  // red (odometry or localization)
  std::vector<Point2> path;                 // blue polyline
  std::vector<Point2> goals;                // magenta crosses
  std::optional<Pose2> robot;               // orange disc with a heading tick
  // The disc's radius; the app passes robot::BoundingRadiusM of the robot model's footprint
  // (the default is about that of the default model, a Pioneer P3-DX).
  double robot_radius_m = 0.322;
  int scale = 2;  // pixels per cell, 1..16
};

// Colours (BGR): free light grey, obstacle black, unknown dark grey.
cv::Mat RenderMapImage(const OccupancyGrid& grid, const MapDrawing& extras = {});
// As above over the vote grid's allocated bounds, with cells outside allocated tiles drawn in
// a paler tone (the paper's "unknown and not yet allocated").
cv::Mat RenderVoteGridImage(const VoteGrid& grid, const MapDrawing& extras = {});
// Map frame to picture pixel (sub-pixel), for overlays drawn by callers.
Point2 MapToImagePixel(const GridGeometry& geometry, int scale, Point2 p_map);

// Writes the picture atomically (.png).
Expected<void> SaveMapImage(const cv::Mat& picture, const std::string& path);

}  // namespace floornav::mapping
