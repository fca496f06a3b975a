#include "floornav/eval/coverage.h"

#include <cmath>
#include <deque>
#include <functional>
#include <opencv2/imgproc.hpp>
#include <optional>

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

namespace {

using mapping::CellIndex;
using mapping::CellState;

// Per cell of `g`, the distance (m) to the nearest cell where `is_source` holds.
cv::Mat DistanceTo(const mapping::GridGeometry& g,
                   const std::function<bool(CellIndex)>& is_source) {
  cv::Mat src(g.height, g.width, CV_8UC1, cv::Scalar(255));
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x)
      if (is_source({x, y})) src.at<std::uint8_t>(y, x) = 0;
  cv::Mat dist;
  cv::distanceTransform(src, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  return dist * g.resolution_m;
}

}  // namespace

ReachableFloor::ReachableFloor(const GroundTruth& truth, Point2 start, double clearance_m)
    : truth_(truth) {
  const auto& g = truth.grid.geometry();
  const auto index = [&](CellIndex c) { return static_cast<std::size_t>(c.y) * g.width + c.x; };
  const cv::Mat to_not_free =
      DistanceTo(g, [&](CellIndex c) { return !truth.Free(g.CellCenter(c)); });
  to_obstacle_m_ =
      DistanceTo(g, [&](CellIndex c) { return truth.grid.at(c) == CellState::kOccupied; });
  const auto clear = [&](CellIndex c) {
    return g.Contains(c) && to_not_free.at<float>(c.y, c.x) >= clearance_m;
  };
  reachable_.assign(static_cast<std::size_t>(g.width) * g.height, 0);
  // The start's cell, or the nearest clear one within 0.5 m.
  const CellIndex s = g.CellAt(start);
  std::optional<CellIndex> seed;
  const int reach = static_cast<int>(std::ceil(0.5 / g.resolution_m));
  double best = 1e9;
  for (int dy = -reach; dy <= reach; ++dy)
    for (int dx = -reach; dx <= reach; ++dx) {
      const CellIndex c{s.x + dx, s.y + dy};
      const double d = std::hypot(dx, dy);
      if (clear(c) && d < best && d <= reach) {
        best = d;
        seed = c;
      }
    }
  if (!seed) return;
  std::deque<CellIndex> open = {*seed};
  reachable_[index(*seed)] = 1;
  while (!open.empty()) {
    const CellIndex c = open.front();
    open.pop_front();
    ++cells_;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const CellIndex n{c.x + dx, c.y + dy};
        if (!clear(n) || reachable_[index(n)]) continue;
        reachable_[index(n)] = 1;
        open.push_back(n);
      }
  }
}

ExploredCoverage ReachableFloor::Measure(const mapping::OccupancyGrid& built,
                                         double obstacle_tolerance_m) const {
  ExploredCoverage c;
  const auto& g = truth_.grid.geometry();
  const double cell_m2 = g.resolution_m * g.resolution_m;
  long mapped = 0;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x)
      if (reachable_[static_cast<std::size_t>(y) * g.width + x] &&
          built.StateAt(g.CellCenter({x, y})) == CellState::kFree)
        ++mapped;
  c.reachable_m2 = area_m2();
  c.mapped_m2 = mapped * cell_m2;
  c.coverage = cells_ > 0 ? static_cast<double>(mapped) / cells_ : 0.0;
  long near_true = 0, within_03 = 0;
  for (int y = 0; y < built.height(); ++y)
    for (int x = 0; x < built.width(); ++x) {
      if (built.at(x, y) != CellState::kOccupied) continue;
      ++c.obstacle_cells;
      const CellIndex t = g.CellAt(built.geometry().CellCenter({x, y}));
      const float d = g.Contains(t) ? to_obstacle_m_.at<float>(t.y, t.x) : 1e9f;
      near_true += d <= obstacle_tolerance_m + 1e-6;
      within_03 += d <= 0.3 + 1e-6;
    }
  c.obstacle_precision =
      c.obstacle_cells > 0 ? static_cast<double>(near_true) / c.obstacle_cells : 1.0;
  c.obstacle_precision_03 =
      c.obstacle_cells > 0 ? static_cast<double>(within_03) / c.obstacle_cells : 1.0;
  return c;
}

}  // namespace floornav::eval
