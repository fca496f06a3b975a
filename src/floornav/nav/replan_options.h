// Replanning: when the navigator checks, replaces, squeezes and forgets (the `nav.replanning`
// section); read by the live map, the route planner and the navigator's mode machine.
#pragma once

#include <string>

#include "floornav/core/error.h"

namespace floornav::nav {

struct ReplanOptions {
  double path_check_period_s = 0.5;         // how often new votes are checked against the path
  double off_path_m = 0.5;                  // farther from the path than this: replan
  double improvement_check_period_s = 3.0;  // how often a possibly better path is looked for
  double improvement_ratio = 0.15;          // a new path replaces the current one only when it is
                                            // shorter than (1 - ratio) * the remaining length
  double planning_pad_m = 3.0;              // the planning grid extends this far around start,
                                            // goal and the known map (unknown = free space)
  double sonar_obstacle_lifetime_s = 20.0;  // a sonar-marked obstacle is forgotten after this
  // A camera obstacle on floor the camera saw free before, with floor seen free behind it (a
  // person, most often one standing in a door), becomes unknown after this long without a
  // frame seeing it again, once 1.5 m or more from the robot (0 = never; docs/mission.md).
  double transient_obstacle_s = 15.0;
  double failure_retry_s = 2.0;  // a failed plan is retried after this long
  int max_plan_failures = 4;     // consecutive failed plans (with recoveries) -> kFailed
  // A goal that falls into the grown zone of a newly mapped wall (its own cell not an
  // obstacle) is replaced by the nearest free point within this distance (0 = kGoalBlocked).
  double goal_shift_m = 0.4;
  // With a reference map, when no path exists with the navigator's safety margin, the planner
  // switches to this margin (negative = never) until the robot has moved squeeze_distance_m
  // from where it switched. A door mapped a little narrow on either side (the reference map
  // and the live map a few cm apart, a jamb's end seen obliquely mapped 0.1-0.2 m into the
  // opening) closes with the margin: the planner's robot with the margin is not much narrower
  // than a door (docs/design-notes-nav.md for the figures behind the default).
  double squeeze_margin_m = 0.0;
  // The same without a reference map, the live map alone saying where the walls are (negative
  // = never). A door a little narrower in the live map than in truth (0.75 m in navigator_test)
  // opens again (docs/design-notes-nav.md).
  double live_squeeze_margin_m = 0.0;
  double squeeze_distance_m = 2.0;
  // The last resort when no route is free (third failed plan in a row): "all" forgets every
  // obstacle more than 1.5 m away, so the robot re-discovers the room; "barrier" forgets only
  // the weakest barrier between the robot and the goal (WeakestBarrier in grid_tools.h), and an
  // obstacle seen again after being forgotten is not forgotten that way again for this goal
  // (when no other barrier is left, "all" follows). "all" is the default: "barrier" has not
  // done better (docs/design-notes-nav.md).
  std::string forget = "all";
};
Expected<void> Validate(const ReplanOptions& o);

template <class V>
void VisitFields(ReplanOptions& o, V& v) {
  v("path_check_period_s", o.path_check_period_s);
  v("off_path_m", o.off_path_m);
  v("improvement_check_period_s", o.improvement_check_period_s);
  v("improvement_ratio", o.improvement_ratio);
  v("planning_pad_m", o.planning_pad_m);
  v("sonar_obstacle_lifetime_s", o.sonar_obstacle_lifetime_s);
  v("transient_obstacle_s", o.transient_obstacle_s);
  v("failure_retry_s", o.failure_retry_s);
  v("max_plan_failures", o.max_plan_failures);
  v("goal_shift_m", o.goal_shift_m);
  v("squeeze_margin_m", o.squeeze_margin_m);
  v("live_squeeze_margin_m", o.live_squeeze_margin_m);
  v("squeeze_distance_m", o.squeeze_distance_m);
  v("forget", o.forget);
}

}  // namespace floornav::nav
