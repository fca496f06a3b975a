#include "floornav/planning/grid_astar.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

namespace floornav::planning {

GridAStarSolver::GridAStarSolver(cv::Mat blocked) : blocked_(std::move(blocked)) {
  const std::size_t n = static_cast<std::size_t>(blocked_.rows) * blocked_.cols;
  g_.assign(n, 0.0);
  stamp_.assign(n, 0);
  parent_.assign(n, -1);
  closed_.assign(n, 0);
}

Expected<GridPath> GridAStarSolver::Solve(mapping::CellIndex start, mapping::CellIndex goal) {
  const int w = blocked_.cols, h = blocked_.rows;
  auto inside = [&](mapping::CellIndex c) { return c.x >= 0 && c.y >= 0 && c.x < w && c.y < h; };
  auto blocked = [&](int x, int y) {
    return x < 0 || y < 0 || x >= w || y >= h || blocked_.at<std::uint8_t>(y, x) != 0;
  };
  if (!inside(start) || !inside(goal)) {
    return MakeError(ErrorCode::kOutOfMap, "grid A*: start or goal outside the {} x {} grid", w, h);
  }
  if (blocked(start.x, start.y))
    return MakeError(ErrorCode::kStartBlocked, "grid A*: start blocked");
  if (blocked(goal.x, goal.y)) return MakeError(ErrorCode::kGoalBlocked, "grid A*: goal blocked");
  if (++generation_ == 0) {
    std::fill(stamp_.begin(), stamp_.end(), 0);
    generation_ = 1;
  }
  auto id = [&](int x, int y) { return static_cast<std::size_t>(y) * w + x; };
  auto octile = [&](int x, int y) {
    const double dx = std::abs(x - goal.x), dy = std::abs(y - goal.y);
    return std::max(dx, dy) + (std::sqrt(2.0) - 1.0) * std::min(dx, dy);
  };
  using Entry = std::pair<double, std::int32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  const std::size_t s = id(start.x, start.y), t = id(goal.x, goal.y);
  stamp_[s] = generation_;
  g_[s] = 0.0;
  parent_[s] = -1;
  closed_[s] = 0;
  open.emplace(octile(start.x, start.y), static_cast<std::int32_t>(s));
  GridPath path;
  static constexpr int kD[8][2] = {{1, 0}, {-1, 0}, {0, 1},  {0, -1},
                                   {1, 1}, {1, -1}, {-1, 1}, {-1, -1}};
  const double diag = std::sqrt(2.0);
  bool found = false;
  while (!open.empty()) {
    const auto [f, u] = open.top();
    open.pop();
    const std::size_t ui = static_cast<std::size_t>(u);
    if (closed_[ui]) continue;
    closed_[ui] = 1;
    ++path.expanded;
    if (ui == t) {
      found = true;
      break;
    }
    const int ux = u % w, uy = u / w;
    for (const auto& d : kD) {
      const int vx = ux + d[0], vy = uy + d[1];
      if (blocked(vx, vy)) continue;
      const bool diagonal = d[0] != 0 && d[1] != 0;
      if (diagonal && (blocked(ux + d[0], uy) || blocked(ux, uy + d[1]))) continue;
      const std::size_t vi = id(vx, vy);
      const double g = g_[ui] + (diagonal ? diag : 1.0);
      if (stamp_[vi] != generation_) {
        stamp_[vi] = generation_;
        closed_[vi] = 0;
        g_[vi] = std::numeric_limits<double>::infinity();
      }
      if (closed_[vi] || g >= g_[vi]) continue;
      g_[vi] = g;
      parent_[vi] = u;
      open.emplace(g + octile(vx, vy), static_cast<std::int32_t>(vi));
    }
  }
  if (!found) return MakeError(ErrorCode::kNoPath, "grid A*: no path");
  path.length_cells = g_[t];
  for (std::int32_t c = static_cast<std::int32_t>(t); c >= 0;
       c = parent_[static_cast<std::size_t>(c)]) {
    path.cells.push_back({c % w, c / w});
    if (static_cast<std::size_t>(c) == s) break;
  }
  std::reverse(path.cells.begin(), path.cells.end());
  return path;
}

Expected<GridPath> GridAStar(const cv::Mat& blocked, mapping::CellIndex start,
                             mapping::CellIndex goal) {
  GridAStarSolver solver(blocked);
  return solver.Solve(start, goal);
}

}  // namespace floornav::planning
