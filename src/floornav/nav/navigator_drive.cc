// The navigator's driving modes (kGoTo, kExplore, kReturnHome) and recovery: planning to the
// goal, replanning, following the path, progress, and what a failed plan leads to.
#include <fmt/format.h>

#include <chrono>
#include <limits>

#include "floornav/core/check.h"
#include "floornav/nav/grid_tools.h"
#include "floornav/nav/internal/navigator_impl.h"

namespace floornav::nav {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// No path to the goal: obstacles forgotten beyond these distances from the robot (weakly seen
// ones at the second failed plan, all at the third; see OnPlanFailure).
constexpr double kForgetWeakBeyondM = 1.0;
// The views planned to, best first, before the choice gives up for this cycle.
constexpr int kFrontierTries = 6;

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

// --- goals ---

void Navigator::Impl::ResetProgress() {
  best_remaining = kInf;
  progress_time = now;
  progress_position = position();
}

void Navigator::Impl::StartGoal(Mode mode) {
  st.mode = mode;
  follower.Clear();
  st.path = {};
  goal_start = now;
  first_plan_of_goal = true;
  plan_failures = 0;
  live.NewGoal();
  SetSqueeze(false);
  recovery.ResetCount();
  replan_requested = true;
  last_improvement_check = now;
  governor.CancelGiveWay();
  ResetProgress();
}

void Navigator::Impl::Fail(const std::string& why) {
  st.mode = Mode::kFailed;
  follower.Clear();
  SetStatus("failed: " + why);
}

void Navigator::Impl::SetDrivingStatus() {
  SetStatus(fmt::format(
      "driving to ({:.2f}, {:.2f}), {:.1f} m{}", st.goal->x, st.goal->y, st.path.length_m,
      route.squeezing() ? fmt::format(" (no path with the {:.2f} m safety margin: "
                                      "planned with {:.2f} m)",
                                      options.safety_margin_m, route.SqueezeMarginM())
                        : ""));
}

// --- planning ---

// Brings the planner's map up to date with the live map (and the goal's surroundings).
Expected<void> Navigator::Impl::RefreshPlannerMap() {
  std::vector<Point2> include = {position()};
  if (st.goal) include.push_back(*st.goal);
  const auto t0 = std::chrono::steady_clock::now();
  const mapping::OccupancyGrid grid = live.ComposePlanning(reference(), include, now);
  auto ok = route.Refresh(grid);
  st.timings.plan_ms = MsSince(t0);
  return ok;
}

// A plan to st.goal; when none exists with the safety margin, one with the squeeze margin
// (not while exploring "paper").
Expected<planning::PlanResult> Navigator::Impl::PlanToGoal() {
  auto result = PlanOnce();
  // Not while exploring toward the unreachable goal ("paper": its routes are ruled out one by
  // one); a frontier view behind a narrow door is reached as a goal is.
  const bool paper = st.mode == Mode::kExplore && explorer.paper();
  if (!result && result.error().code == ErrorCode::kNoPath && !paper && route.MaySqueeze()) {
    SetSqueeze(true);
    auto squeezed = PlanToGoal();
    if (squeezed) return squeezed;
    SetSqueeze(false);
  }
  return result;
}

// A plan to st.goal with the current margin; a goal in the grown zone of a wall (not in the
// wall itself) is replaced by the nearest point the robot can stand on, within goal_shift_m.
Expected<planning::PlanResult> Navigator::Impl::PlanOnce() {
  FLOORNAV_CHECK(st.goal.has_value());
  if (auto ok = RefreshPlannerMap(); !ok) return tl::unexpected(ok.error());
  const auto t0 = std::chrono::steady_clock::now();
  auto result = route.Plan(position(), *st.goal);
  if (!result && result.error().code == ErrorCode::kGoalBlocked) {
    if (const auto shifted = route.ShiftedGoal(*st.goal, live.votes(), reference())) {
      auto again = route.Plan(position(), *shifted);
      if (again) result = std::move(again);
    }
  }
  st.timings.plan_ms += MsSince(t0);
  ++st.timings.plans;
  return result;
}

void Navigator::Impl::AdoptPath(const planning::PlanResult& result) {
  std::vector<Point2> waypoints = result.path.waypoints;
  if (result.start_escaped) waypoints.insert(waypoints.begin(), position());
  planning::Path path{waypoints, PolylineLength(waypoints)};
  if (!first_plan_of_goal) ++st.timings.replans;
  first_plan_of_goal = false;
  // A frontier view's heading is its goal heading, as a goal's (none while exploring "paper").
  follower.SetPath(waypoints, st.goal_yaw_rad);
  st.path = path;
  // Progress is measured along the new path, but a new path is no progress by itself: the
  // stuck clock keeps running unless the robot moved since it was last reset (a robot that
  // replans every cycle in front of an obstacle must still be found stuck).
  best_remaining = kInf;
  if (Distance(position(), progress_position) >= options.recovery.stuck_progress_m) {
    progress_time = now;
    progress_position = position();
  }
}

// --- the driving modes ---

VelocityCommand Navigator::Impl::NavigateStep(double dt) {
  const auto& ro = options.replanning;
  if (options.goal_timeout_s > 0 && ToSeconds(now - goal_start) > options.goal_timeout_s) {
    Fail(fmt::format("goal not reached within {:.0f} s", options.goal_timeout_s));
    return {};
  }
  if (st.mode == Mode::kExplore && !explorer.paper() && !ExploreStep()) return {};
  CheckPath();
  LookForBetterPath();
  // Past the narrow place: back to the safety margin (and to squeezing again if needed).
  if (route.PastSqueeze(position())) {
    SetSqueeze(false);
    replan_requested = true;
  }
  if (replan_requested || !follower.HasPath()) {
    if (plan_failures > 0 && ToSeconds(now - last_failure) < ro.failure_retry_s) return {};
    replan_requested = false;
    auto result = PlanToGoal();
    if (!result) {
      OnPlanFailure(result.error());
      return {};
    }
    plan_failures = 0;
    AdoptPath(*result);
    if (st.mode == Mode::kGoTo || st.mode == Mode::kReturnHome) SetDrivingStatus();
  }
  VelocityCommand cmd = FollowPath(dt);
  if (!Moving(st.mode)) return {};
  if (ToSeconds(now - progress_time) > options.recovery.stuck_window_s) {
    SetStatus("no progress: recovering");
    StartRecovery(RecoveryStep::kBackOff);
    return {};
  }
  return cmd;
}

// Exploration by views of the frontiers: re-checks the view driven to, looks from a view
// reached, picks the next one. False when the cycle stops here (the exploration ended, the robot
// looks from a view, a look-around started, or a failed plan waits for its retry).
bool Navigator::Impl::ExploreStep() {
  if (explorer.TimeUp(now)) {
    EndExploration("exploration time limit reached");
    return false;
  }
  if (explorer.Looking(now)) return false;
  if (explorer.LookDone(now)) {
    explorer.EndLook();
    if (explorer.current()) explorer.ViewLooked(live.WithMarks(now), explorer.current()->pose);
    explorer.SetCurrent(std::nullopt);
    st.goal.reset();
  }
  if (st.goal && explorer.current()) {
    bool stale = false;
    if (explorer.CheckDue(now)) {
      explorer.NoteCheck(now);
      const double gain = explorer.ViewGain(live.WithMarks(now), explorer.current()->pose);
      // Mapped on the way: what is left of it is not worth the drive any more.
      stale = gain < options.explore.min_gain_m2 ||
              gain < options.explore.stale_fraction * explorer.current()->gain_m2;
    }
    // A recovery (no progress, a failed plan) cleared the path, or the view is overdue: it is
    // not reached.
    const auto& eo = options.explore;
    const bool overdue = ToSeconds(now - view_start) >
                         eo.view_timeout_s + eo.view_timeout_s_per_m * explorer.current()->path_m;
    const bool lost = (replan_requested && !follower.HasPath()) || overdue;
    if (!stale && !lost) return true;
    if (lost) explorer.ViewUnreachable(explorer.current()->pose);
  }
  st.goal.reset();
  st.goal_yaw_rad.reset();
  explorer.SetCurrent(std::nullopt);
  replan_requested = false;
  if (plan_failures > 0 && ToSeconds(now - last_failure) < options.replanning.failure_retry_s)
    return false;
  if (!SelectView()) {
    if (!explorer.looked_around() && options.recovery.look_around_rad > 0) {
      // Nothing left in view: look around once before calling it complete.
      explorer.set_looked_around(true);
      StartRecovery(RecoveryStep::kLookAround);
      SetStatus("exploring: no frontier in view, looking around");
      return false;
    }
    EndExploration("exploration complete: " + FinalExploration().Describe());
    return false;
  }
  explorer.set_looked_around(false);
  explorer.NoteCheck(now);
  return true;
}

// The room a view needs: the planner's robot with its margin where it stands, and with the
// squeeze margin (replanning.live_squeeze_margin_m, when squeezing is on) on the way.
ViewReach Navigator::Impl::ViewClearance() const {
  const double half = options.robot_width_m / 2;
  const double squeeze = options.replanning.live_squeeze_margin_m;
  return {half + options.safety_margin_m + options.explore.stand_extra_m,
          half + (squeeze >= 0 ? squeeze : options.safety_margin_m)};
}

// Plans to the best views (at most kFrontierTries); the first a plan reaches becomes the goal,
// with its heading. Views no plan reaches are not chosen again in this exploration. Publishes
// the exploration's picture of the map the views were ranked on.
bool Navigator::Impl::SelectView() {
  if (auto ok = RefreshPlannerMap(); !ok) return false;
  const mapping::OccupancyGrid grid = live.WithMarks(now);
  const std::vector<ExploreView> views =
      explorer.RankViews(grid, ViewClearance(), pose.T_map_base, kFrontierTries);
  const std::vector<Frontier> frontiers = FindFrontiers(grid, options.explore.min_frontier_cells);
  st.frontiers = static_cast<int>(frontiers.size());
  const bool chosen = PlanToView(views);
  st.exploration = std::make_shared<const ExplorePicture>(explorer.Picture(grid, frontiers, {}));
  return chosen;
}

// The first of `views` a plan reaches becomes the goal, with its heading (SelectView).
bool Navigator::Impl::PlanToView(const std::vector<ExploreView>& views) {
  const Point2 robot = position();
  for (const ExploreView& v : views) {
    const Point2 place = v.pose.translation();
    planning::PlanResult result;
    if (Distance(place, robot) < 2 * options.follower.goal_tolerance_m) {
      result.path = {{robot, place}, Distance(robot, place)};  // turn to look from here
    } else {
      st.goal = place;
      auto planned = PlanToGoal();
      if (!planned) {
        st.goal.reset();
        explorer.ViewUnreachable(v.pose);
        continue;
      }
      result = std::move(*planned);
    }
    st.goal = place;
    st.goal_yaw_rad = v.pose.yaw_rad;
    explorer.SetCurrent(v);
    view_start = now;
    AdoptPath(result);
    SetStatus(
        fmt::format("exploring: view from ({:.1f}, {:.1f}) at {:.0f} deg, {:.1f} m2 unknown "
                    "in view, {:.1f} m away; {} frontiers",
                    place.x, place.y, RadToDeg(v.pose.yaw_rad), v.gain_m2, v.path_m, st.frontiers));
    return true;
  }
  return false;
}

// Why no view is left, per frontier cluster: published as the exploration's last picture.
ExploreEnd Navigator::Impl::FinalExploration() {
  const mapping::OccupancyGrid grid = live.WithMarks(now);
  const std::vector<Frontier> frontiers = FindFrontiers(grid, options.explore.min_frontier_cells);
  const std::vector<FrontierFate> fates =
      explorer.FrontierFates(grid, ViewClearance(), pose.T_map_base, frontiers);
  st.exploration = std::make_shared<const ExplorePicture>(explorer.Picture(grid, frontiers, fates));
  return ExploreEnd::Count(fates, options.explore.view_tries);
}

void Navigator::Impl::EndExploration(const std::string& why) {
  st.mode = Mode::kReached;
  follower.Clear();
  st.path = {};
  SetStatus(why);
}

// The rest of the path against new votes (every path_check_period_s while the map changes).
void Navigator::Impl::CheckPath() {
  if (!follower.HasPath() || st.map_version == checked_map_version ||
      ToSeconds(now - last_path_check) < options.replanning.path_check_period_s)
    return;
  last_path_check = now;
  checked_map_version = st.map_version;
  if (!RefreshPlannerMap()) return;
  const PathProjection proj = ProjectOntoPath(follower.path(), position(), 0);
  std::vector<Point2> rest = {proj.point};
  rest.insert(rest.end(), follower.path().begin() + proj.segment + 1, follower.path().end());
  rest = route.SkipEscape(rest);
  if (!route.IsPathFree(planning::Path{rest, PolylineLength(rest)})) replan_requested = true;
}

// A clearly better path (shorter than 1 - improvement_ratio of the rest) replaces the current.
void Navigator::Impl::LookForBetterPath() {
  const auto& ro = options.replanning;
  if (!follower.HasPath() || replan_requested ||
      ToSeconds(now - last_improvement_check) < ro.improvement_check_period_s)
    return;
  last_improvement_check = now;
  auto result = PlanToGoal();
  if (!result) return;
  const PathProjection proj = ProjectOntoPath(follower.path(), position());
  const double remaining = RemainingLength(follower.path(), proj) + proj.distance_m;
  if (result->path.length_m < (1.0 - ro.improvement_ratio) * remaining) AdoptPath(*result);
}

VelocityCommand Navigator::Impl::FollowPath(double dt) {
  const double limit =
      ForwardSpeedLimit(governor.assessment().front_clearance_m, st.command.linear_mps,
                        options.follower.max_linear_mps, options.safety);
  const FollowerOutput out =
      follower.Step(pose.T_map_base, dt, st.command, options.safety.enabled ? limit : 1e9);
  // Progress bookkeeping.
  if (best_remaining == kInf) {
    best_remaining = out.remaining_m;
  } else if (out.remaining_m < best_remaining - options.recovery.stuck_progress_m) {
    recovery.ResetCount();
    best_remaining = out.remaining_m;
    progress_time = now;
    progress_position = position();
  }
  if (out.cross_track_m > options.replanning.off_path_m) replan_requested = true;
  if (out.done) OnPathDone();
  return out.command;
}

void Navigator::Impl::OnPathDone() {
  follower.Clear();
  st.path = {};
  if (st.mode == Mode::kExplore && !explorer.paper()) {
    explorer.StartLook(now);  // at the view, facing its way: ExploreStep waits, then weighs it
    replan_requested = true;
    return;
  }
  st.mode = Mode::kReached;
  SetStatus(explorer.paper() ? "reached the exploration goal" : "goal reached");
}

// A plan failed: decide between retry, recovery and giving up.
void Navigator::Impl::OnPlanFailure(const Error& error) {
  const bool blocked_route =
      error.code == ErrorCode::kNoPath || error.code == ErrorCode::kGoalBlocked;
  if (st.mode == Mode::kExplore && explorer.paper() && blocked_route) {
    EndExploration("exploration complete: every route to the unreachable goal is ruled out");
    return;
  }
  ++plan_failures;
  last_failure = now;
  follower.Clear();
  st.path = {};
  if (plan_failures >= options.replanning.max_plan_failures) {
    Fail(std::string(ToString(error.code)) + ": " + error.message);
    return;
  }
  if (blocked_route && st.mode != Mode::kExplore && plan_failures >= 2) {
    ForgetObstacles(error);
    return;
  }
  SetStatus(fmt::format("planning failed ({}), recovering", error.message));
  StartRecovery(error.code == ErrorCode::kStartBlocked ? RecoveryStep::kBackOff
                                                       : RecoveryStep::kLookAround);
}

// No route at all (second failed plan or later): the map may hold false obstacles (a person
// seen in a door, a jamb mapped too wide from afar, a warped wall). Forget the weakly seen
// obstacles away from the robot, then (last resort, third failed plan) the weakest barrier
// with replanning.forget "barrier", else every obstacle beyond a short radius: they are planned
// as unknown (free) and come back as soon as the camera sees them again. With a reference map,
// only obstacles where it knows free floor are forgotten (new walls in space it never saw are
// real). A goal inside obstacles the robot has only seen is treated the same way.
void Navigator::Impl::ForgetObstacles(const Error& error) {
  const bool last_resort = plan_failures >= 3;
  const Point2 robot = position();
  int forgotten = 0;
  if (last_resort && options.replanning.forget == "barrier" && st.goal) {
    const double radius = options.robot_width_m / 2 + options.safety_margin_m;
    forgotten = live.ForgetWeakestBarrier(robot, *st.goal, reference(), radius, now);
    if (forgotten > 0) ++st.map_version;
  }
  const bool barrier = forgotten > 0;
  if (!barrier) {
    const int min_vote = options.mapping.grid.min_vote;
    forgotten = live.ForgetObstacles(last_resort ? kForgetAllBeyondM : kForgetWeakBeyondM,
                                     last_resort ? min_vote - 1 : min_vote / 2, robot, reference());
    if (forgotten > 0) ++st.map_version;
  }
  live.ClearMarks();
  SetStatus(fmt::format("no path ({}): forgot {} {}obstacle cells{}, replanning", error.message,
                        forgotten,
                        barrier       ? "barrier "
                        : last_resort ? ""
                                      : "weakly seen ",
                        reference() ? " on the reference map's free floor" : ""));
}

// --- recovery ---

void Navigator::Impl::StartRecovery(RecoveryStep step) {
  if (st.mode != Mode::kRecovering) st.resume_mode = st.mode;
  ++st.timings.recoveries;
  if (!recovery.Start(step, now, pose.T_odom_base)) {
    st.mode = st.resume_mode;
    if (st.mode == Mode::kExplore && explorer.GiveUpStuckView()) {
      // A view the robot cannot get to is no reason to end the exploration: another one.
      recovery.ResetCount();
      st.goal.reset();
      st.goal_yaw_rad.reset();
      follower.Clear();
      st.path = {};
      replan_requested = false;
      SetStatus(fmt::format("exploring: stuck after {} recoveries, the view given up",
                            options.recovery.max_consecutive));
      return;
    }
    Fail(fmt::format("stuck after {} recoveries", options.recovery.max_consecutive));
    return;
  }
  st.mode = Mode::kRecovering;
}

void Navigator::Impl::EndRecovery() {
  st.mode = st.resume_mode;
  replan_requested = true;
  ResetProgress();
  follower.Clear();
  st.path = {};
}

// A back-off, then a replan from there (no look-around).
void Navigator::Impl::BackOffAndReplan() {
  StartRecovery(RecoveryStep::kBackOff);
  recovery.SetBackOffOnly();
}

VelocityCommand Navigator::Impl::RecoveryCommand() {
  if (recovery.step() == RecoveryStep::kBackOff && FollowedByAMover()) return {};
  const bool rear_blocked = governor.has_scan() && governor.assessment().rear_clearance_m <=
                                                       options.safety.stop_distance_m * 0.5;
  const VelocityCommand back = recovery.BackOffCommand();
  const RecoveryOutput out = recovery.Step(now, pose.T_odom_base, rear_blocked, [&] {
    return governor.GuardBlocks(back,
                                governor.guard_enabled() ? SweepPoints() : std::vector<Point2>{});
  });
  if (out.finished) {
    EndRecovery();
    return {};
  }
  if (out.status) SetStatus(out.status);
  return out.command;
}

}  // namespace floornav::nav
