#include "floornav/nav/explorer.h"

#include <algorithm>
#include <limits>

#include "floornav/nav/grid_tools.h"
#include "floornav/nav/internal/options_check.h"

namespace floornav::nav {

using detail::NonNegative;
using detail::Positive;

Expected<void> Validate(const ExploreOptions& o) {
  if (o.strategy != "frontier" && o.strategy != "paper")
    return MakeError(ErrorCode::kConfig, "strategy must be 'frontier' or 'paper', got '{}'",
                     o.strategy);
  if (o.min_frontier_cells < 1)
    return MakeError(ErrorCode::kConfig, "min_frontier_cells must be >= 1");
  FLOORNAV_NAV_TRY(Positive(o.frontier_reached_m, "frontier_reached_m"));
  FLOORNAV_NAV_TRY(Positive(o.target_check_period_s, "target_check_period_s"));
  FLOORNAV_NAV_TRY(NonNegative(o.size_weight_m, "size_weight_m"));
  FLOORNAV_NAV_TRY(Positive(o.paper_goal_distance_m, "paper_goal_distance_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.max_time_s, "max_time_s"));
  return {};
}

void Explorer::Start(bool paper, Timestamp now) {
  paper_ = paper;
  visited_.clear();
  start_ = now;
  looked_around_ = false;
}

std::vector<FrontierTarget> Explorer::RankFrontiers(const mapping::OccupancyGrid& map,
                                                    const planning::CSpaceGrid& cspace,
                                                    Point2 robot) const {
  const std::vector<Frontier> frontiers = FindFrontiers(map, options_.min_frontier_cells);
  std::vector<FrontierTarget> scored;
  for (const Frontier& f : frontiers) {
    double best = std::numeric_limits<double>::infinity();
    std::optional<Point2> target;
    for (Point2 c : f.cells) {
      if (cspace.IsBlocked(c)) continue;
      const double d = SquaredNorm(c - f.centroid);
      if (d < best) {
        best = d;
        target = c;
      }
    }
    if (!target || Visited(*target)) continue;
    scored.push_back({Distance(robot, *target) - options_.size_weight_m * f.size_cells, *target});
  }
  std::sort(scored.begin(), scored.end(),
            [](const FrontierTarget& a, const FrontierTarget& b) { return a.cost < b.cost; });
  return scored;
}

bool Explorer::Visited(Point2 target) const {
  bool visited = false;
  for (Point2 v : visited_)
    if (Distance(v, target) < 2.0 * options_.frontier_reached_m) visited = true;
  return visited;
}

bool Explorer::TimeUp(Timestamp now) const {
  return options_.max_time_s > 0 && ToSeconds(now - start_) > options_.max_time_s;
}

bool Explorer::CheckDue(Timestamp now) const {
  return ToSeconds(now - last_check_) >= options_.target_check_period_s;
}

bool Explorer::TargetStale(const mapping::VoteGrid& live, Point2 target, double resolution_m) {
  const mapping::CellState s = live.StateAt(target);
  bool unknown_near = false;
  const double r = resolution_m;
  for (int dy = -1; dy <= 1 && !unknown_near; ++dy)
    for (int dx = -1; dx <= 1 && !unknown_near; ++dx)
      if (live.StateAt(target + Point2{dx * r, dy * r}) == mapping::CellState::kUnknown)
        unknown_near = true;
  return s != mapping::CellState::kFree || !unknown_near;
}

Point2 Explorer::PaperGoal(const Pose2& T_map_base, std::optional<Point2> given) const {
  return given.value_or(T_map_base * Point2{options_.paper_goal_distance_m, 0.0});
}

}  // namespace floornav::nav
