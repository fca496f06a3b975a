#include "floornav/eval/ground_truth.h"

#include <algorithm>
#include <cmath>

#include "floornav/sim/simulator.h"

namespace floornav::eval {

Expected<GroundTruth> GroundTruth::Make(const sim::World& world, const nav::NavigatorOptions& nav,
                                        double resolution_m) {
  GroundTruth t{sim::RasterizeWorld(world, resolution_m), planning::VisibilityPlanner([&] {
                  planning::PlannerOptions p = nav.planning;
                  p.robot_width_m = nav.robot_width_m;
                  p.safety_margin_m = nav.safety_margin_m;
                  p.unknown = "obstacle";
                  p.goal_in_obstacle = "reject";
                  return p;
                }()),
                std::nullopt};
  if (auto ok = t.planner.SetMap(t.grid); !ok) return tl::unexpected(ok.error());
  if (world.grid_walls) t.source_map = world.grid_walls->grid;
  return t;
}

bool GroundTruth::Free(Point2 p) const {
  if (grid.StateAt(p) != mapping::CellState::kFree) return false;
  return !source_map || source_map->StateAt(p) == mapping::CellState::kFree;
}

Expected<void> GroundTruth::CheckGoal(Point2 goal, const char* which,
                                      std::optional<Point2> from) const {
  const auto& g = grid.geometry();
  const Point2 lo = g.origin,
               hi = g.origin + Point2{g.width * g.resolution_m, g.height * g.resolution_m};
  if (goal.x < lo.x || goal.y < lo.y || goal.x >= hi.x || goal.y >= hi.y)
    return MakeError(ErrorCode::kGoalBlocked,
                     "{} ({:.2f}, {:.2f}) is outside the world ({:.1f}..{:.1f}, {:.1f}..{:.1f} m)",
                     which, goal.x, goal.y, lo.x, hi.x, lo.y, hi.y);
  if (!Free(goal))
    return MakeError(ErrorCode::kGoalBlocked,
                     "{} ({:.2f}, {:.2f}) lies inside a wall or an obstacle of the world", which,
                     goal.x, goal.y);
  if (planner.CSpace().IsBlocked(goal))
    return MakeError(ErrorCode::kGoalBlocked,
                     "{} ({:.2f}, {:.2f}) is too close to an obstacle for the robot to stand "
                     "there (it needs {:.2f} m clearance)",
                     which, goal.x, goal.y,
                     planner.options().robot_width_m / 2 + planner.options().safety_margin_m);
  if (from && !Shortest(*from, goal))
    return MakeError(ErrorCode::kNoPath,
                     "{} ({:.2f}, {:.2f}) cannot be reached from ({:.2f}, "
                     "{:.2f}) in the world (use --explore to map what can be reached)",
                     which, goal.x, goal.y, from->x, from->y);
  return {};
}

std::optional<double> GroundTruth::Shortest(Point2 a, Point2 b) const {
  auto r = planner.Plan(a, b);
  if (!r) return std::nullopt;
  return r->path.length_m + (r->start_escaped ? Distance(a, r->start_used) : 0.0);
}

std::optional<Point2> GroundTruth::NearestOpen(Point2 from, double max_m,
                                               const std::function<bool(Point2)>& accept) const {
  const double step = grid.geometry().resolution_m;
  for (double r = step; r <= max_m; r += step) {
    const int n = std::max(8, static_cast<int>(2 * kPi * r / step));
    for (int i = 0; i < n; ++i) {
      const double a = 2 * kPi * i / n;
      const Point2 p = from + r * Point2{std::cos(a), std::sin(a)};
      if (Free(p) && !planner.CSpace().IsBlocked(p) && accept(p)) return p;
    }
  }
  return std::nullopt;
}

std::optional<Point2> GroundTruth::RandomReachable(std::mt19937_64& rng, Point2 from, double min_m,
                                                   double max_m, int tries) const {
  const auto& g = grid.geometry();
  std::uniform_int_distribution<int> ux(0, std::max(0, g.width - 1));
  std::uniform_int_distribution<int> uy(0, std::max(0, g.height - 1));
  for (int i = 0; i < tries; ++i) {
    const Point2 p = g.CellCenter({ux(rng), uy(rng)});
    const double d = Distance(p, from);
    if (d < min_m || d > max_m) continue;
    if (!Free(p)) continue;
    if (planner.CSpace().IsBlocked(p)) continue;
    // Keep goals away from the C-space border so the goal tolerance circle is free too.
    bool clear = true;
    for (double a = 0; a < 2 * kPi && clear; a += kPi / 4)
      if (planner.CSpace().IsBlocked(p + 0.15 * Point2{std::cos(a), std::sin(a)})) clear = false;
    if (!clear) continue;
    if (Shortest(from, p)) return p;
  }
  return std::nullopt;
}

}  // namespace floornav::eval
