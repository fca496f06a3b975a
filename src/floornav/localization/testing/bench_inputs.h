// Test-only: the localization benchmarks' inputs (localization_bench), shared with the test
// that checks the benchmark peers compute floornav's result on them.
#pragma once

#include <opencv2/core.hpp>

#include "floornav/core/geometry.h"
#include "floornav/localization/internal/correlative.h"
#include "floornav/localization/internal/correlative_peer.h"
#include "floornav/localization/internal/likelihood_field.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::localization::testing {

// The global map under ../shared/data and where the local windows are cut from it.
inline constexpr const char* kBenchMap = "maps/willow_garage/willow-full-0.05.yaml";
inline constexpr Pose2 kBenchTruth{20.0, 22.0, 0.5};

// A size_m window of `global` at kBenchTruth, degraded with the default Degradation, seed 5.
mapping::OccupancyGrid BenchLocalMap(const mapping::OccupancyGrid& global, double size_m);

// The correlative search benchmark: a 6 m window's wall points (0.25 m apart) relative to their
// centroid, every 0.1 m cell within 3 m of where the truth puts the centroid and every 2
// degrees within 30 degrees of the true yaw, on the likelihood profile's search grids.
struct BenchSearch {
  internal::FieldSearchGrids grids;
  internal::CorrelativeQuery query;
};
BenchSearch MakeBenchSearch(const mapping::OccupancyGrid& global);

// The same search for the two-level peer: its query, and the wall score grid (the search
// grids' finest level) as CV_16SC1.
internal::PeerQuery PeerQueryOf(const internal::CorrelativeQuery& query);
cv::Mat WallScores(const internal::FieldSearchGrids& grids);

}  // namespace floornav::localization::testing
