#include "floornav/eval/coverage.h"

#include <cmath>

namespace floornav::eval {

MappedCoverage CoverageFrom(const GroundTruth& truth, const mapping::OccupancyGrid& built, Point2 p,
                            double range_m, double tolerance_m) {
  MappedCoverage c;
  const double step = truth.grid.resolution_m();
  int walls_known = 0, free_total = 0, free_known = 0;
  constexpr int kRays = 72;
  for (int k = 0; k < kRays; ++k) {
    const double a = 2 * kPi * k / kRays;
    const Point2 dir{std::cos(a), std::sin(a)};
    const Point2 side{-dir.y, dir.x};
    ++c.rays;
    for (double t = 0.3; t <= range_m; t += step) {
      const Point2 q = p + t * dir;
      const mapping::CellState s = truth.grid.StateAt(q);
      if (s == mapping::CellState::kOccupied) {
        ++c.wall_rays;
        bool known = false;
        for (double u = -tolerance_m; u <= tolerance_m + 1e-9 && !known; u += 0.05)
          for (double v = -tolerance_m; v <= tolerance_m + 1e-9 && !known; v += 0.05)
            known = built.StateAt(q + u * dir + v * side) == mapping::CellState::kOccupied;
        if (known) ++walls_known;
        break;
      }
      if (s != mapping::CellState::kFree) break;
      ++free_total;
      if (built.StateAt(q) == mapping::CellState::kFree) ++free_known;
    }
  }
  c.walls = c.wall_rays > 0 ? static_cast<double>(walls_known) / c.wall_rays : 0.0;
  c.free = free_total > 0 ? static_cast<double>(free_known) / free_total : 0.0;
  return c;
}

}  // namespace floornav::eval
