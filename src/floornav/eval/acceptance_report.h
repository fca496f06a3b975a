// The acceptance run's report: every goal's outcome, per world and overall figures; as JSON
// (acceptance.json) and as a few lines for people.
#pragma once

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "floornav/core/geometry.h"

namespace floornav::eval {

struct GoalOutcome {
  std::string world;
  Point2 start;
  Point2 goal;
  bool reached = false;
  int collisions = 0;
  double time_s = 0.0;
  double distance_m = 0.0;
  double shortest_path_m = 0.0;
  double path_ratio = 0.0;
  double goal_error_m = 0.0;            // |true final position - goal|
  double final_position_error_m = 0.0;  // |estimated - true| at the end
  double final_yaw_error_rad = 0.0;
  // > 0: no goal was reachable from where the last goal left the robot (the C-space of a
  // corner it was pressed into), so the robot was carried this far before this goal.
  double carried_m = 0.0;
  // The navigator said reached while the robot truly stood kReachedToleranceM or more away.
  bool false_reached = false;
  // Continuous mode: after a goal the navigator gave up on or ran out of time for, it
  // relocalized against the map it built: whether it found a pose, and how far that pose was
  // from the truth (NaN when none).
  bool relocalization_tried = false;
  bool relocalized = false;
  double relocalization_error_m = NAN;
  std::string status;
};

struct AcceptanceReport {
  std::vector<GoalOutcome> goals;
  struct WorldSummary {
    std::string world;
    int people = 0;  // walking people in the world (its own and the crowd)
    int goals = 0;
    int reached = 0;
    int collisions = 0;
    int false_reached = 0;  // goals called reached with the robot truly >= 0.5 m away
    int lost = 0;           // continuous: relocalizations against the built map after a failure
    int relocalized = 0;    // ... that found a pose
    std::string camera;     // the camera the navigator used
    double mean_time_s = 0.0;
    double mean_path_ratio = 0.0;
  };
  std::vector<WorldSummary> worlds;
  bool keep_map = false;
  bool continuous = false;
  int total_goals = 0;
  int total_false_reached = 0;
  int total_reached = 0;
  int total_collisions = 0;
  double reached_fraction = 0.0;
  double mean_time_s = 0.0;
  double mean_path_ratio = 0.0;
  double wall_time_s = 0.0;
};

nlohmann::json ToJson(const AcceptanceReport& report);
std::string Summary(const AcceptanceReport& report);

}  // namespace floornav::eval
