// A driving phase of a run and its figures against the ground truth: the phase runner drives
// the rig until the navigator finishes or the time is up, and fills a PhaseReport.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "floornav/core/geometry.h"
#include "floornav/core/progress.h"
#include "floornav/eval/ground_truth.h"
#include "floornav/eval/rig.h"
#include "floornav/nav/grid_tools.h"
#include "floornav/nav/types.h"

namespace floornav::eval {

// A goal counts as reached when the navigator says so and the robot truly stands this close.
inline constexpr double kReachedToleranceM = 0.5;

struct PhaseReport {
  std::string name;
  bool reached = false;
  // The navigator said reached, whatever the truth (reached && !claimed_reached never holds;
  // claimed_reached && !reached is a goal called reached while the robot truly stood at least
  // kReachedToleranceM away).
  bool claimed_reached = false;
  std::string status;  // the navigator's last status line
  std::string mode;    // its final mode
  int collisions = 0;
  double time_s = 0.0;
  double distance_m = 0.0;  // true distance driven
  Point2 start;             // true start position
  std::optional<Point2> goal;
  std::optional<double> shortest_path_m;  // planner on the true map, same robot
  std::optional<double> path_ratio;       // distance_m / shortest_path_m
  double final_position_error_m = 0.0;    // |estimated - true| at the end
  double final_yaw_error_rad = 0.0;
  double goal_error_m = 0.0;                   // |true final position - goal|
  std::optional<double> localization_time_s;   // phase 3: until localized
  std::optional<double> localization_error_m;  // phase 3: error when localized
  std::optional<double> localization_yaw_error_rad;
  std::int64_t replans = 0;
  std::int64_t sonar_stops = 0;
  std::int64_t give_ways = 0;  // the robot stood still for a mover ahead
  std::int64_t sonar_obstacles = 0;
  std::int64_t stalls = 0;  // contacts found by the wheels not moving (nav.safety.stall_time_s)
  std::int64_t recoveries = 0;
  std::int64_t relocalizations = 0;
  nav::MapAccuracy map;  // the navigator's map against the true map at the end of the phase
};

// The navigator is done with its task (reached, failed or idle).
bool Finished(nav::Mode m);

// The counters at the start of a phase; Finish fills the figures every phase reports (mode,
// collisions, time, distance, final pose error, navigator counters, map accuracy).
struct PhaseStart {
  int collisions = 0;
  double time_s = 0.0;
  double distance_m = 0.0;
  nav::NavigatorTimings timings;

  static PhaseStart Begin(Rig& rig, const std::string& name, PhaseReport& report);
  void Finish(Rig& rig, const GroundTruth& truth, PhaseReport& report) const;
};

// Counts the cycles of a whole run on one progress display (none: no display).
struct PhaseProgress {
  Progress* progress = nullptr;
  long* done = nullptr;
};

// Drives until the navigator finishes, the timeout or Rig::StopRequested; fills the common phase
// figures, the localization time and error (when the navigator localizes during the phase) and, for
// a phase with a goal, whether it was truly reached and the path ratio. `after_cycle` (optional)
// runs after every cycle (an exploration's coverage samples).
void RunPhase(Rig& rig, const std::string& name, double timeout_s, PhaseProgress progress,
              PhaseReport& report, const GroundTruth& truth,
              const std::function<void()>& after_cycle = {});

}  // namespace floornav::eval
