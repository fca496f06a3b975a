// Private to localization: the likelihood profile's pieces (see map_matcher.h, "profile").
// A global map becomes a field of distances to its nearest occupied cell; a local map becomes
// points (its wall cells and its free cells away from walls, in metres, so the two maps may have
// any resolutions); a pose is scored by how close the wall points land to global walls and
// how few free points land on them.
#pragma once

#include <vector>

#include "floornav/core/geometry.h"
#include "floornav/localization/internal/correlative.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::localization::internal {

struct LikelihoodField {
  mapping::GridGeometry geometry;
  std::vector<float> distance_m;  // Euclidean distance of each cell to the nearest occupied one
  // Distance at a point (bilinear between cell centres); outside the grid: a large value.
  double DistanceAt(Point2 p) const;
};
// Keeps one point per square of `spacing` (the first in row-major cell order).
void Thin(std::vector<Point2>& pts, double spacing);

LikelihoodField BuildLikelihoodField(const mapping::OccupancyGrid& global);

// Local map points in the local frame (metres). walls: occupied cells, one per square of
// wall_spacing_m; free: free cells at least free_clearance_m from any occupied cell, one per
// square of free_spacing_m. Unknown cells give nothing.
struct FieldPoints {
  std::vector<Point2> walls;
  std::vector<Point2> free;
};
FieldPoints SampleFieldPoints(const mapping::OccupancyGrid& local, double wall_spacing_m,
                              double free_spacing_m, double free_clearance_m);

struct FieldScoring {
  double sigma_m = 0.1;
  double free_cost = 0.5;
  double on_wall_m = 0.05;  // a free point this close to a global occupied cell is on a wall
};

// Per wall point: mean of exp(-d^2 / 2 sigma^2) over the wall points, minus free_cost per free
// point on a global wall (per wall point). At most 1; unknown space neither helps nor costs.
double FieldScore(const LikelihoodField& field, const FieldPoints& points, const Pose2& T,
                  const FieldScoring& scoring);

// Pattern search on FieldScore from T (steps 0.1 m and 1 degree, halved down to 1 cm and
// 0.1 degree): the best pose nearby.
Pose2 RefineOnField(const LikelihoodField& field, const FieldPoints& points, Pose2 T,
                    const FieldScoring& scoring);

// Wall directions of an occupancy map: a 360-bin histogram (1 degree bins from -180) of the
// direction in which the smoothed occupancy falls off (from walls into the open), weighted by
// its gradient, circularly smoothed by a Gaussian of sigma_deg. Needs no straight segments.
std::vector<double> WallDirectionHistogram(const mapping::OccupancyGrid& grid, double sigma_deg);

// The rotations (multiples of step_rad from -pi) under which the local histogram lines up with
// the global one at least `keep_fraction` as well as under the best rotation.
std::vector<double> AlignedYaws(const std::vector<double>& local, const std::vector<double>& global,
                                double step_rad, double keep_fraction);

// The branch-and-bound search's grids (internal::SearchCorrelative) on cells of cell_m (a whole
// number of global cells, at least one): wall scores 100 exp(-d^2 / 2 sigma^2), the best of the
// global cells a search cell covers, max-pooled over `levels` levels; free scores -100
// free_cost on search cells a quarter or more occupied; the cells the global map knows, where
// the rotation centre may land.
struct FieldSearchGrids {
  mapping::GridGeometry geometry;  // of the search cells
  ScorePyramid walls;
  ScorePyramid free;
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;
};
FieldSearchGrids BuildFieldSearchGrids(const mapping::OccupancyGrid& global,
                                       const LikelihoodField& field, double cell_m, double sigma_m,
                                       double free_cost, int levels);

}  // namespace floornav::localization::internal
