// Test-only helpers for localization (library floornav_localization_testing): CARMEN laser
// logs, local maps built from their scans, and local windows cut from a global map.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::localization::testing {

// One FLASER line of a CARMEN log: ranges over a 180 degree fan (first beam at -90 degrees),
// the laser pose (world frame, as corrected by SLAM in "corrected" logs) and the timestamp.
struct LaserScan {
  std::vector<double> ranges_m;
  Pose2 laser_pose;
  Pose2 odom_pose;
  double timestamp_s = 0;
};

// Reads the FLASER lines of a CARMEN log, plain or gzip-compressed.
Expected<std::vector<LaserScan>> ReadCarmenLog(const std::string& path);

// Ray-casts scans [first, last) into a log-odds grid (+0.85 hit, -0.4 free, clamped at 4),
// expressed in the frame `T_world_local` names (cells: occupied > 0.4, free < -0.4).
// Ranges at or above max_range_m are treated as no return.
mapping::OccupancyGrid BuildLocalMap(const std::vector<LaserScan>& scans, std::size_t first,
                                     std::size_t last, const Pose2& T_world_local,
                                     double resolution_m, double max_range_m);

// A square window of side size_m, centred on the local frame's origin, cut out of `global`
// (nearest cell) after placing the local frame at T_global_local. Outside the window: unknown.
mapping::OccupancyGrid CutWindow(const mapping::OccupancyGrid& global, const Pose2& T_global_local,
                                 double size_m);

struct Degradation {
  double flip_fraction = 0.01;  // fraction of known cells whose free/occupied state flips
  int missing_pieces = 3;       // wall pieces (0.3-0.6 m squares) erased to unknown
  int clutter_blobs = 4;        // small occupied blobs (0.1-0.3 m) put in free space
};
void Degrade(mapping::OccupancyGrid& grid, const Degradation& d, std::mt19937& rng);

// Square corners (amplitude 90 or 270 within 30 degrees, both walls at least 0.5 m long)
// farther apart than 1 m.
int CountDistinctCorners(const mapping::OccupancyGrid& grid);

}  // namespace floornav::localization::testing
