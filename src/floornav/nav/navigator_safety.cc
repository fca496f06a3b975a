// The navigator's side of the safety governor: what a block, a mover ahead, a stall or the
// sweep guard makes the mode machine do (marks, back-offs, status lines).
#include <fmt/format.h>

#include "floornav/nav/internal/navigator_impl.h"

namespace floornav::nav {

// Giving way, the sweep guard, the sonar filter (the last word before the wheels), the block
// handling and the stall check, in this order.
VelocityCommand Navigator::Impl::Govern(VelocityCommand cmd) {
  governor.RecordFrontEcho(now, pose.T_odom_base, odom_linear_mps, odom_angular_radps);
  const bool giving_way = GivingWay();
  if (giving_way) cmd = {};
  cmd = GuardSweep(cmd);
  const SafetyFilterResult filtered =
      FilterCommand(cmd, governor.assessment(), odom_linear_mps, options.safety);
  st.front_blocked = filtered.front_blocked;
  st.front_clearance_m = governor.assessment().front_clearance_m;
  HandleBlock(filtered, cmd, giving_way);
  cmd = filtered.command;
  if (Stalled()) cmd = {};
  return cmd;
}

// An obstacle that stays longer than safety.blocked_wait_s is marked into the planning map and
// the robot switches paths; a block marking does not resolve ends in a back-off and a replan; a
// blocker that moves is given way instead (once a block).
void Navigator::Impl::HandleBlock(const SafetyFilterResult& filtered, const VelocityCommand& wanted,
                                  bool giving_way) {
  const bool wants_forward = wanted.linear_mps > 0.0 || follower.HasPath();
  if (giving_way) {
    governor.HoldFront(now);
    return;
  }
  if (!(Moving(st.mode) && filtered.front_blocked && wants_forward)) {
    governor.OnNotBlocked(now, filtered.front_blocked);
    return;
  }
  const bool recovering = st.mode == Mode::kRecovering;
  const BlockStep step = governor.OnBlocked(now, recovering);
  if (step == BlockStep::kFirstStop) {
    ++st.timings.sonar_stops;
  } else if (step == BlockStep::kGiveWay) {
    GiveWay();  // GivingWay() holds the robot from the next cycle on
  } else if (step == BlockStep::kMark || step == BlockStep::kBackOff) {
    // The obstacle stays: mark it and switch paths; if marking changes nothing (the echo is an
    // obstacle the map already has, seen at a cone edge) or the robot is still blocked after
    // its mark, back off and replan from there.
    const bool marked = step == BlockStep::kMark && MarkSonarObstacles();
    if (!marked && !recovering) {
      SetStatus("still blocked: backing off");
      BackOffAndReplan();
      governor.EndBlock();
    }
  }
  // (A recovery or a failure just started keeps its own status.)
  if (Moving(st.mode) && !st.status_text.starts_with("stopped") && !governor.giving_way())
    SetStatus(
        fmt::format("stopped: obstacle {:.2f} m ahead", governor.assessment().front_clearance_m));
}

// True while the robot gives way (SafetyOptions::give_way_s); waiting for a person is not
// being stuck.
bool Navigator::Impl::GivingWay() {
  switch (governor.UpdateGiveWay(now, Moving(st.mode))) {
    case GiveWayState::kNone:
      return false;
    case GiveWayState::kEnded:
      ResetProgress();
      if (st.mode == Mode::kGoTo || st.mode == Mode::kReturnHome) SetDrivingStatus();
      return false;
    case GiveWayState::kWaiting:
      ResetProgress();
      return true;
  }
  return false;
}

// Starts standing still (GivingWay() holds the robot until the wait ends).
void Navigator::Impl::GiveWay() {
  governor.StartGiveWay(now);
  ++st.timings.give_ways;
  SetStatus(fmt::format("giving way: something moves {:.2f} m ahead",
                        governor.assessment().front_clearance_m));
}

// During a back-off: what stood ahead follows the robot back. Ends the recovery and gives
// way instead (backing further only draws the person after the robot).
bool Navigator::Impl::FollowedByAMover() {
  if (!governor.has_scan() ||
      !(governor.assessment().front_clearance_m <= options.safety.stop_distance_m) ||
      !governor.MayGiveWay())
    return false;
  EndRecovery();
  if (!Moving(st.mode)) return false;
  GiveWay();
  return true;
}

// True when something was marked: the beam centres ahead. When only a cone edge blocks and
// a back-off has not helped already (no progress since), the edge's points: the echo lies
// somewhere on that arc, and without a mark every new plan leads into it again. Not at the
// first block: a person's edge echoes, marked, close the corridor behind them for the marks'
// lifetime.
bool Navigator::Impl::MarkSonarObstacles() {
  const SafetyAssessment& a = governor.assessment();
  const bool use_edges = a.front_obstacles_base.empty() && recovery.consecutive() > 0;
  const std::vector<Point2>& points =
      use_edges ? a.front_edge_obstacles_base : a.front_obstacles_base;
  if (points.empty()) return false;
  MarkForPlanning(points);
  ++st.timings.sonar_obstacles;
  SetStatus("obstacle stays: marked into the map, replanning");
  return true;
}

// Obstacle points (base_link) into the planning map for replanning.sonar_obstacle_lifetime_s,
// and a replan.
void Navigator::Impl::MarkForPlanning(const std::vector<Point2>& points_base) {
  live.Mark(points_base, pose.T_map_base, now);
  ++st.map_version;
  replan_requested = true;
}

// The wheels do not move under a forward command for safety.stall_time_s: the body touches what
// the sonar misses. Marks the bumper's width just ahead (the sweep guard and the planner keep
// off it) and backs off.
bool Navigator::Impl::Stalled() {
  const bool driving = Moving(st.mode) && st.mode != Mode::kRecovering;
  if (!governor.Stalled(now, driving, st.command.linear_mps, odom_linear_mps)) return false;
  MarkForPlanning(governor.BumperPoints());
  ++st.timings.stalls;
  SetStatus("stalled: something the sonar does not see touches the front, backing off");
  BackOffAndReplan();
  return true;
}

std::vector<Point2> Navigator::Impl::SweepPoints() const {
  return governor.SweepPoints(now, pose.T_odom_base, pose.T_map_base,
                              st.localized ? &live : nullptr);
}

VelocityCommand Navigator::Impl::GuardSweep(const VelocityCommand& cmd) {
  if (!governor.guard_enabled()) return cmd;
  if (cmd.linear_mps == 0.0 && cmd.angular_radps == 0.0) return cmd;
  return governor.GuardSweep(cmd, now, SweepPoints());
}

}  // namespace floornav::nav
