// The acceptance run's report: every goal's outcome, per world and overall figures; as JSON
// (acceptance.json) and as a few lines for people.
#pragma once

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
  std::string status;
};

struct AcceptanceReport {
  std::vector<GoalOutcome> goals;
  struct WorldSummary {
    std::string world;
    int goals = 0;
    int reached = 0;
    int collisions = 0;
    double mean_time_s = 0.0;
    double mean_path_ratio = 0.0;
  };
  std::vector<WorldSummary> worlds;
  bool keep_map = false;
  int total_goals = 0;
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
