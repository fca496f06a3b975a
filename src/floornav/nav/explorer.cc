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
  FLOORNAV_NAV_TRY(Positive(o.target_check_period_s, "target_check_period_s"));
  if (o.headings < 1) return MakeError(ErrorCode::kConfig, "headings must be >= 1");
  FLOORNAV_NAV_TRY(Positive(o.viewpoint_spacing_m, "viewpoint_spacing_m"));
  FLOORNAV_NAV_TRY(Positive(o.min_gain_m2, "min_gain_m2"));
  FLOORNAV_NAV_TRY(Positive(o.view_cost_m, "view_cost_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.turn_cost_m_per_rad, "turn_cost_m_per_rad"));
  if (!(o.stale_fraction >= 0 && o.stale_fraction < 1))
    return MakeError(ErrorCode::kConfig, "stale_fraction must be in [0, 1)");
  FLOORNAV_NAV_TRY(NonNegative(o.look_dwell_s, "look_dwell_s"));
  if (o.view_tries < 1) return MakeError(ErrorCode::kConfig, "view_tries must be >= 1");
  if (o.stuck_views < 0) return MakeError(ErrorCode::kConfig, "stuck_views must be >= 0");
  FLOORNAV_NAV_TRY(NonNegative(o.tried_radius_m, "tried_radius_m"));
  FLOORNAV_NAV_TRY(Positive(o.view_timeout_s, "view_timeout_s"));
  FLOORNAV_NAV_TRY(NonNegative(o.view_timeout_s_per_m, "view_timeout_s_per_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.stand_extra_m, "stand_extra_m"));
  FLOORNAV_NAV_TRY(Positive(o.paper_goal_distance_m, "paper_goal_distance_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.max_time_s, "max_time_s"));
  return {};
}

Expected<void> Validate(const SurveyOptions& o) {
  FLOORNAV_NAV_TRY(Positive(o.radius_m, "survey radius_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.done_m, "survey done_m"));
  FLOORNAV_NAV_TRY(Positive(o.neighbour_m, "survey neighbour_m"));
  if (o.min_cells < 1) return MakeError(ErrorCode::kConfig, "survey min_cells must be >= 1");
  FLOORNAV_NAV_TRY(NonNegative(o.cells_per_m, "survey cells_per_m"));
  return {};
}

namespace {

// Whether no obstacle cell of `map` lies on the segment from `a` to `b` (sampled every cell,
// the ends excluded).
bool LineOfSight(const mapping::OccupancyGrid& map, Point2 a, Point2 b) {
  const double d = Distance(a, b);
  const double step = map.geometry().resolution_m;
  for (double t = step; t < d - step; t += step)
    if (map.StateAt(a + (b - a) * (t / d)) == mapping::CellState::kOccupied) return false;
  return true;
}

// Whether the free cell (x, y) of `map` has an unknown 4-neighbour (outside the grid is unknown).
bool NextToUnknown(const mapping::OccupancyGrid& map, int x, int y) {
  using mapping::CellState;
  const auto& g = map.geometry();
  const auto state = [&](int cx, int cy) {
    return g.Contains({cx, cy}) ? map.at(cx, cy) : CellState::kUnknown;
  };
  return state(x + 1, y) == CellState::kUnknown || state(x - 1, y) == CellState::kUnknown ||
         state(x, y + 1) == CellState::kUnknown || state(x, y - 1) == CellState::kUnknown;
}

}  // namespace

void Explorer::Start(bool paper, Timestamp now) {
  paper_ = paper;
  visited_.clear();
  tried_.clear();
  unreachable_.clear();
  failed_looks_.clear();
  current_.reset();
  look_until_.reset();
  stuck_views_ = 0;
  start_ = now;
  looked_around_ = false;
}

// The survey's frontier cells, in row-major order: free, next to unknown space, within
// radius_m of `centre`, farther than done_m from every visited target, in sight of `centre`.
std::vector<Point2> Explorer::SurveyFrontier(const mapping::OccupancyGrid& map, Point2 centre,
                                             const SurveyOptions& survey) const {
  const auto& g = map.geometry();
  std::vector<Point2> frontier;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      if (map.at(x, y) != mapping::CellState::kFree) continue;
      const Point2 p = g.CellCenter({x, y});
      if (Distance(p, centre) > survey.radius_m) continue;
      if (!NextToUnknown(map, x, y)) continue;
      bool done = false;
      for (Point2 v : visited_) done = done || Distance(v, p) < survey.done_m;
      if (!done && LineOfSight(map, centre, p)) frontier.push_back(p);
    }
  return frontier;
}

std::optional<Point2> Explorer::NextSurveyTarget(const mapping::OccupancyGrid& map, Point2 centre,
                                                 Point2 robot, const SurveyOptions& survey) const {
  const std::vector<Point2> frontier = SurveyFrontier(map, centre, survey);
  std::optional<Point2> best;
  double best_score = -1e9;
  for (Point2 f : frontier) {
    int cells = 0;
    for (Point2 q : frontier) cells += Distance(f, q) < survey.neighbour_m;
    if (cells < survey.min_cells) continue;
    const double score = cells - survey.cells_per_m * Distance(f, robot);
    if (score > best_score) {
      best_score = score;
      best = f;
    }
  }
  return best;
}

bool Explorer::TimeUp(Timestamp now) const {
  return options_.max_time_s > 0 && ToSeconds(now - start_) > options_.max_time_s;
}

bool Explorer::CheckDue(Timestamp now) const {
  return ToSeconds(now - last_check_) >= options_.target_check_period_s;
}

Point2 Explorer::PaperGoal(const Pose2& T_map_base, std::optional<Point2> given) const {
  return given.value_or(T_map_base * Point2{options_.paper_goal_distance_m, 0.0});
}

}  // namespace floornav::nav
