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
  std::optional<Pose2> kidnap_pose;  // where the robot was carried (true pose)
  std::vector<std::string> notes;    // honest remarks (fallbacks, weak phases)
};

nlohmann::json ToJson(const PhaseReport& phase);
nlohmann::json ToJson(const MissionReport& report);
// A few lines for people.
std::string Summary(const MissionReport& report);

}  // namespace floornav::eval
