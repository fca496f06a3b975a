// The simulated mission's report: per phase figures against the ground truth, the camera used,
// timing and notes; as JSON (report.json) and as a few lines for people.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "floornav/core/geometry.h"
#include "floornav/eval/phase.h"

namespace floornav::eval {

// An exploration's coverage at one moment of the phase (against the true map).
struct CoverageSample {
  double time_s = 0.0;      // since the exploration started
  double distance_m = 0.0;  // true distance driven since then
  double coverage = 0.0;    // of the reachable floor, the fraction the built map calls free
  double mapped_m2 = 0.0;
};

// The exploration phase against the truth (eval::ReachableFloor): how much of the floor the
// robot can reach the map it built calls free, how fast, at what driving cost.
struct ExplorationReport {
  std::string strategy;  // nav.explore.strategy
  double reachable_m2 = 0.0;
  double mapped_m2 = 0.0;
  double coverage = 0.0;
  double obstacle_precision = 1.0;     // built obstacle cells within 0.1 m of a true obstacle
  double obstacle_precision_03 = 1.0;  // ... within 0.3 m (the pose estimate's drift)
  long obstacle_cells = 0;
  double time_s = 0.0;
  double distance_m = 0.0;
  std::optional<double> distance_per_m2;  // distance_m / mapped_m2
  std::optional<double> time_to_90_s;     // first sample at 90 % coverage
  std::optional<double> time_to_95_s;
  bool timed_out = false;              // stopped by the phase's time limit (the map is kept)
  std::vector<CoverageSample> series;  // every sample period, and at the end
};

struct MissionReport {
  std::string world;
  std::string robot;
  std::string camera_source;  // "sim calibration", "camera file PATH" or the fallback note
  nlohmann::json calibration;
  std::vector<PhaseReport> phases;
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  double median_cycle_ms = 0.0;
  int total_collisions = 0;
  std::optional<Pose2> kidnap_pose;              // where the robot was carried (true pose)
  std::vector<std::string> notes;                // honest remarks (fallbacks, weak phases)
  std::optional<ExplorationReport> exploration;  // with --explore
  // false in an autosave (the run was still going: the phases so far, the totals at that
  // moment); true in the report of a run that ended, on its own or stopped.
  bool complete = true;
  // What stopped the run before its end ("SIGINT", "SIGTERM"); empty when it ended on its own.
  std::string interrupted_by;
};

nlohmann::json ToJson(const PhaseReport& phase);
nlohmann::json ToJson(const ExplorationReport& exploration);
nlohmann::json ToJson(const MissionReport& report);
// A few lines for people.
std::string Summary(const MissionReport& report);

}  // namespace floornav::eval
