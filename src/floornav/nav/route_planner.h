// The route planner: the visibility planner with the navigator's robot and margins, the door
// squeeze (no path with the safety margin: plan with the squeeze margin until the robot has
// moved squeeze_distance_m), the goal shift out of a wall's grown zone, and the escape part of
// a path that starts inside the grown zone.
#pragma once

#include <optional>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/mapping/vote_grid.h"
#include "floornav/nav/replan_options.h"
#include "floornav/planning/planner.h"

namespace floornav::nav {

class RoutePlanner {
 public:
  // `planner`: the planner's options for the navigator's robot (robot width, unknown space,
  // unknown cost resolved); its safety margin is replaced by `safety_margin_m` or a squeeze
  // margin. `resolution_m`: the live map's.
  RoutePlanner(const planning::PlannerOptions& planner, double safety_margin_m,
               const ReplanOptions& replan, double resolution_m);

  // A reference map was given or removed: squeeze margins change, the spare planner goes.
  void SetHasReference(bool has_reference);
  // Switches between the safety margin and the squeeze margin; `robot` is where a squeeze
  // starts. The other planner is kept with its map, so switching back costs an incremental
  // update, not a rebuild.
  void SetSqueeze(bool on, Point2 robot);
  bool squeezing() const { return squeezing_; }
  // replanning.squeeze_margin_m with a reference map, live_squeeze_margin_m without.
  double SqueezeMarginM() const;
  // Whether a failed plan may be retried squeezed (not squeezing, a squeeze margin smaller
  // than the safety margin).
  bool MaySqueeze() const;
  // Squeezing, and more than squeeze_distance_m from where it started.
  bool PastSqueeze(Point2 robot) const;
  double safety_margin_m() const { return safety_margin_m_; }

  Expected<void> Refresh(const mapping::OccupancyGrid& grid);
  Expected<planning::PlanResult> Plan(Point2 start, Point2 goal);
  bool IsPathFree(const planning::Path& path) const { return planner_.IsPathFree(path); }
  // The nearest point within goal_shift_m the robot can stand on, for a goal in a grown zone
  // but not in an obstacle of `live` or `reference`; nullopt when none (or no map yet).
  std::optional<Point2> ShiftedGoal(Point2 goal, const mapping::VoteGrid& live,
                                    const mapping::OccupancyGrid* reference) const;
  // `path` from its first free point within the planner's escape distance (unchanged when it
  // starts free or never gets free that soon): a robot inside the grown zone follows a path
  // whose first centimetres are blocked, which is no reason to replan.
  std::vector<Point2> SkipEscape(const std::vector<Point2>& path) const;

  const planning::VisibilityPlanner& planner() const { return planner_; }

 private:
  planning::PlannerOptions WithMargin(double margin_m) const;

  planning::PlannerOptions base_;
  double safety_margin_m_;
  ReplanOptions replan_;
  double resolution_m_;
  bool has_reference_ = false;
  planning::VisibilityPlanner planner_;
  std::optional<planning::VisibilityPlanner> spare_;  // the other margin's
  bool squeezing_ = false;
  Point2 squeeze_start_;
};

}  // namespace floornav::nav
