// How much of what the robot would see from a place the built map knows, measured by casting
// rays in the TRUE map: a place whose surroundings are mostly unknown to the built map cannot
// be recognised there, whatever the matcher.
#pragma once

#include "floornav/core/geometry.h"
#include "floornav/eval/ground_truth.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::eval {

struct MappedCoverage {
  int rays = 0;
  int wall_rays = 0;   // rays that hit a wall within range
  double walls = 0.0;  // fraction of those walls known as obstacles
  double free = 0.0;   // fraction of the crossed free cells known as free
};

// What the robot would see from p by turning in place (72 rays in the TRUE map out to
// range_m), and how much of it the built map knows: the walls the rays hit that the built map
// has as obstacles (within tolerance_m, the built map is not exact) and the free cells they
// cross that it has as free.
MappedCoverage CoverageFrom(const GroundTruth& truth, const mapping::OccupancyGrid& built, Point2 p,
                            double range_m, double tolerance_m = 0.2);

}  // namespace floornav::eval
