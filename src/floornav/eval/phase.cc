#include "floornav/eval/phase.h"

#include <fmt/format.h>

#include <cmath>

namespace floornav::eval {

bool Finished(nav::Mode m) {
  return m == nav::Mode::kReached || m == nav::Mode::kFailed || m == nav::Mode::kIdle;
}

PhaseStart PhaseStart::Begin(Rig& rig, const std::string& name, PhaseReport& report) {
  report.name = name;
  report.start = rig.sim().TruePose().translation();
  return {rig.sim().CollisionCount(), rig.sim().TimeS(), rig.sim().DistanceTravelledM(),
          rig.nav().State().timings};
}

void PhaseStart::Finish(Rig& rig, const GroundTruth& truth, PhaseReport& report) const {
  sim::Simulator& sim = rig.sim();
  const nav::NavigatorState s = rig.nav().State();
  report.mode = std::string(nav::ToString(s.mode));
  report.collisions = sim.CollisionCount() - collisions;
  report.time_s = sim.TimeS() - time_s;
  report.distance_m = sim.DistanceTravelledM() - distance_m;
  const Pose2 truth_pose = rig.TruePoseAtEstimate();
  report.final_position_error_m = Distance(s.T_map_base.translation(), truth_pose.translation());
  report.final_yaw_error_rad = std::abs(AngleDifference(s.T_map_base.yaw_rad, truth_pose.yaw_rad));
  report.replans = s.timings.replans - timings.replans;
  report.sonar_stops = s.timings.sonar_stops - timings.sonar_stops;
  report.give_ways = s.timings.give_ways - timings.give_ways;
  report.sonar_obstacles = s.timings.sonar_obstacles - timings.sonar_obstacles;
  report.stalls = s.timings.stalls - timings.stalls;
  report.recoveries = s.timings.recoveries - timings.recoveries;
  report.relocalizations = s.timings.relocalizations - timings.relocalizations;
  report.map = nav::CompareMaps(rig.nav().Map().ToOccupancyGrid(), truth.grid);
}

namespace {

// The phase's outcome once driving stopped: reached (by the navigator's word and the truth),
// the status line, and the goal error and path ratio of a phase with a goal.
void JudgeOutcome(Rig& rig, double timeout_s, const GroundTruth& truth, PhaseReport& report) {
  const nav::NavigatorState s = rig.nav().State();
  report.status = s.status_text;
  report.reached = s.mode == nav::Mode::kReached;
  report.claimed_reached = report.reached;
  if (!Finished(s.mode) && rig.StopRequested())
    report.status = fmt::format("stopped on request: {}", s.status_text);
  else if (!Finished(s.mode))
    report.status = fmt::format("timed out after {:.0f} s: {}", timeout_s, s.status_text);
  if (!report.goal) return;
  report.goal_error_m = Distance(rig.sim().TruePose().translation(), *report.goal);
  if (report.reached && report.goal_error_m >= kReachedToleranceM) {
    report.reached = false;
    report.status =
        fmt::format("the navigator says reached, but the robot truly stands {:.2f} m from the goal",
                    report.goal_error_m);
  }
  report.shortest_path_m = truth.Shortest(report.start, *report.goal);
  if (report.shortest_path_m && *report.shortest_path_m > 0.05 && report.reached)
    report.path_ratio = report.distance_m / *report.shortest_path_m;
}

}  // namespace

void RunPhase(Rig& rig, const std::string& name, double timeout_s, PhaseProgress progress,
              PhaseReport& report, const GroundTruth& truth,
              const std::function<void()>& after_cycle) {
  sim::Simulator& sim = rig.sim();
  const PhaseStart begin = PhaseStart::Begin(rig, name, report);
  const double t0 = begin.time_s;
  bool was_localized = rig.nav().State().localized;
  while (sim.TimeS() - t0 < timeout_s) {
    rig.Cycle(name);
    const nav::NavigatorState s = rig.nav().State();
    if (!was_localized && s.localized) {
      report.localization_time_s = sim.TimeS() - t0;
      const Pose2 truth_pose = rig.TruePoseAtEstimate();
      report.localization_error_m = Distance(s.T_map_base.translation(), truth_pose.translation());
      report.localization_yaw_error_rad =
          std::abs(AngleDifference(s.T_map_base.yaw_rad, truth_pose.yaw_rad));
    }
    was_localized = s.localized;
    if (after_cycle) after_cycle();
    if (progress.progress) {
      ++*progress.done;
      if (*progress.done % 10 == 0)
        progress.progress->Update(*progress.done, fmt::format("{}: {}", name, s.status_text));
    }
    if (Finished(s.mode) || rig.StopRequested()) break;
  }
  begin.Finish(rig, truth, report);
  JudgeOutcome(rig, timeout_s, truth, report);
}

}  // namespace floornav::eval
