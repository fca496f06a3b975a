#include "floornav/nav/route_planner.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace floornav::nav {

RoutePlanner::RoutePlanner(const planning::PlannerOptions& planner, double safety_margin_m,
                           const ReplanOptions& replan, double resolution_m)
    : base_(planner),
      safety_margin_m_(safety_margin_m),
      replan_(replan),
      resolution_m_(resolution_m),
      planner_(WithMargin(safety_margin_m)) {}

planning::PlannerOptions RoutePlanner::WithMargin(double margin_m) const {
  planning::PlannerOptions p = base_;
  p.safety_margin_m = margin_m;
  return p;
}

void RoutePlanner::SetHasReference(bool has_reference) {
  has_reference_ = has_reference;
  spare_.reset();  // its margin depends on whether a reference map is given
}

void RoutePlanner::SetSqueeze(bool on, Point2 robot) {
  if (squeezing_ == on) return;
  squeezing_ = on;
  squeeze_start_ = robot;
  if (!spare_) spare_.emplace(WithMargin(on ? SqueezeMarginM() : safety_margin_m_));
  std::swap(planner_, *spare_);
}

double RoutePlanner::SqueezeMarginM() const {
  return has_reference_ ? replan_.squeeze_margin_m : replan_.live_squeeze_margin_m;
}

bool RoutePlanner::MaySqueeze() const {
  const double squeeze = SqueezeMarginM();
  return !squeezing_ && squeeze >= 0 && squeeze < safety_margin_m_;
}

bool RoutePlanner::PastSqueeze(Point2 robot) const {
  return squeezing_ && Distance(robot, squeeze_start_) > replan_.squeeze_distance_m;
}

Expected<void> RoutePlanner::Refresh(const mapping::OccupancyGrid& grid) {
  return planner_.HasMap() ? planner_.UpdateMap(grid) : planner_.SetMap(grid);
}

Expected<planning::PlanResult> RoutePlanner::Plan(Point2 start, Point2 goal) {
  return planner_.Plan(start, goal);
}

std::optional<Point2> RoutePlanner::ShiftedGoal(Point2 goal, const mapping::VoteGrid& live,
                                                const mapping::OccupancyGrid* reference) const {
  const double max_shift = replan_.goal_shift_m;
  if (max_shift <= 0 || !planner_.HasMap()) return std::nullopt;
  const Point2 g = goal;
  if (live.StateAt(g) == mapping::CellState::kOccupied) return std::nullopt;
  if (reference && reference->StateAt(g) == mapping::CellState::kOccupied) return std::nullopt;
  const planning::CSpaceGrid& cspace = planner_.CSpace();
  const double step = resolution_m_;
  for (double r = step; r <= max_shift + 1e-9; r += step) {
    const int n = std::max(8, static_cast<int>(std::ceil(2 * kPi * r / step)));
    for (int k = 0; k < n; ++k) {
      const double a = 2 * kPi * k / n;
      const Point2 p = g + r * Point2{std::cos(a), std::sin(a)};
      if (!cspace.IsBlocked(p)) return p;
    }
  }
  return std::nullopt;
}

std::vector<Point2> RoutePlanner::SkipEscape(const std::vector<Point2>& path) const {
  if (path.size() < 2 || !planner_.HasMap()) return path;
  const planning::CSpaceGrid& cspace = planner_.CSpace();
  if (!cspace.IsBlocked(path[0])) return path;
  const double step = 0.5 * resolution_m_;
  double walked = 0.0;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const double len = Distance(path[i], path[i + 1]);
    for (double s = step; s <= len + 1e-9; s += step) {
      if (walked + s > base_.max_escape_m) return path;
      const Point2 p = path[i] + (s / std::max(len, 1e-9)) * (path[i + 1] - path[i]);
      if (!cspace.IsBlocked(p)) {
        std::vector<Point2> out = {p};
        out.insert(out.end(), path.begin() + static_cast<std::ptrdiff_t>(i) + 1, path.end());
        return out;
      }
    }
    walked += len;
  }
  return path;
}

}  // namespace floornav::nav
