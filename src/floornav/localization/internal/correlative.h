// Private to localization: exhaustive correlative search of a small local map in the global map
// (branch and bound over x, y and yaw on max-pooled score grids). See map_matcher.h, step 3b.
#pragma once

#include <cstdint>
#include <vector>

#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::localization::internal {

// Per-cell scores of the global map (int8, +100 = a perfect hit) and their max-pooled levels:
// level k holds, at (x, y), the maximum over cells [x, x + 2^k) x [y, y + 2^k).
struct ScorePyramid {
  int width = 0;
  int height = 0;
  std::vector<std::vector<std::int8_t>> levels;
  int at(int level, int x, int y) const {
    if (static_cast<unsigned>(x) >= static_cast<unsigned>(width) ||
        static_cast<unsigned>(y) >= static_cast<unsigned>(height))
      return 0;
    return levels[level][static_cast<std::size_t>(y) * width + x];
  }
};
ScorePyramid BuildPyramid(std::vector<std::int8_t> base, int width, int height, int levels);

struct CorrelativeQuery {
  std::vector<Point2> wall_points;  // local frame, relative to the rotation centre
  std::vector<Point2> free_points;  // local frame, relative to the rotation centre
  std::vector<double> yaws;         // candidate rotations
  // Cells where the rotation centre may land: [x0, x1] x [y0, y1] of the global grid.
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;
  int keep = 4;  // best mutually distinct poses kept
  double distinct_xy_m = 0.6;
  double distinct_yaw_rad = 0.14;
  int min_score = 0;  // poses scoring less are not reported (prunes the search)
};

struct CorrelativePose {
  Point2 centre;  // where the rotation centre lands (global frame)
  double yaw = 0;
  int score = 0;  // sum of wall and free point scores
};

// Best first, mutually distinct.
std::vector<CorrelativePose> SearchCorrelative(const ScorePyramid& walls, const ScorePyramid& free,
                                               const mapping::GridGeometry& geometry,
                                               const CorrelativeQuery& query);

}  // namespace floornav::localization::internal
