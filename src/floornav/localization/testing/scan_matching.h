// Test-only: incremental scan matching, the way a robot with a laser draws its local map with
// its odometry as the prior. Scans are placed in order; each scan's pose is predicted from the
// previous estimate and the odometry increment, then refined, within a bounded window, by
// matching the scan's end points against a distance field of the end points already placed.
#pragma once

#include <cstddef>
#include <vector>

#include "floornav/core/geometry.h"
#include "floornav/localization/testing/localization_testing.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::localization::testing {

struct ScanMatchOptions {
  // The refined pose stays within this of the prediction along each axis (metres) and in
  // heading (degrees): the odometry's error between two consecutive scans.
  // Chosen on the logs' tune halves (window_m among 0.05, 0.1 and 0.2; window_deg among 1 to
  // 16: the raw logs' odometry turns by several degrees between some consecutive scans).
  double window_m = 0.1;
  double window_deg = 12.0;
  // The likelihood field's spread (internal::FieldScoring::sigma_m): an end point scores
  // exp(-d^2 / 2 sigma^2) at distance d from the nearest end point already placed (tune
  // halves: 0.03, 0.05, 0.1).
  double sigma_m = 0.05;
  // Subtracted from the score at the window's edge (quadratic in the offset per axis), so the
  // odometry wins where the scan fits equally well anywhere (along a corridor). Tune halves:
  // 0, 0.02, 0.1, 0.2.
  double prior_weight = 0.1;
  // A scan with fewer end points than this keeps its prediction.
  int min_points = 20;
};

template <class V>
void VisitFields(ScanMatchOptions& o, V& v) {
  v("window_m", o.window_m);
  v("window_deg", o.window_deg);
  v("sigma_m", o.sigma_m);
  v("prior_weight", o.prior_weight);
  v("min_points", o.min_points);
}

// The poses of scans [first, last) in the frame of scans[first]'s pose (so the first is the
// origin), placed as ScanMatchOptions says: the prediction of scan i is the estimate of scan
// i - 1 composed with laser_pose[i-1]^-1 * laser_pose[i]; the field (cells of resolution_m)
// holds the end points (ranges in (0.05, max_range_m)) of the scans placed so far at their
// estimated poses. Empty when the range is.
std::vector<Pose2> ScanMatchedPoses(const std::vector<LaserScan>& scans, std::size_t first,
                                    std::size_t last, const ScanMatchOptions& options,
                                    double resolution_m, double max_range_m);

// BuildLocalMap of scans [first, last) at their ScanMatchedPoses, in the frame of the first
// scan's pose.
mapping::OccupancyGrid BuildScanMatchedMap(const std::vector<LaserScan>& scans, std::size_t first,
                                           std::size_t last, const ScanMatchOptions& options,
                                           double resolution_m, double max_range_m);

}  // namespace floornav::localization::testing
