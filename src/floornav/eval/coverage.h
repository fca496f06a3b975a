// How much of the floor the built map knows, measured against the TRUE map: from a place (what
// the robot would see there, by casting rays: a place whose surroundings are mostly unknown to
// the built map cannot be recognised there, whatever the matcher), and over the whole floor the
// robot can reach (an exploration's coverage).
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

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

// An exploration's result against the truth.
struct ExploredCoverage {
  double reachable_m2 = 0.0;  // the floor the robot can reach (ReachableFloor)
  double mapped_m2 = 0.0;     // ... that the built map calls free
  double coverage = 0.0;      // mapped_m2 / reachable_m2
  long obstacle_cells = 0;    // the built map's obstacle cells
  // Of those, the fraction within the tolerance of a true obstacle (1 when there are none),
  // and within 0.3 m (a map shifted by the pose estimate's drift, not a phantom obstacle).
  double obstacle_precision = 1.0;
  double obstacle_precision_03 = 1.0;
};

// The floor the robot can reach from a start in the TRUE map: the free cells (GroundTruth::Free)
// at least `clearance_m` (half the robot's width) from every cell that is not free, connected
// (8-neighbours) to the start's cell (or to the nearest such cell within 0.5 m of it).
class ReachableFloor {
 public:
  ReachableFloor(const GroundTruth& truth, Point2 start, double clearance_m);

  double area_m2() const {
    return cells_ * truth_.grid.resolution_m() * truth_.grid.resolution_m();
  }
  // The built map against it: the reachable cells it calls free (sampled at the true cells'
  // centres), and its obstacle cells within obstacle_tolerance_m of a true obstacle.
  ExploredCoverage Measure(const mapping::OccupancyGrid& built,
                           double obstacle_tolerance_m = 0.1) const;

 private:
  const GroundTruth& truth_;
  std::vector<std::uint8_t> reachable_;  // row-major over truth.grid
  long cells_ = 0;
  cv::Mat to_obstacle_m_;  // per true cell, the distance to the nearest true obstacle
};

}  // namespace floornav::eval
