// The main job (`floornav mission`, `make demo`): the paper's whole system in the simulator.
//
//   1. calibration: the camera is calibrated in the simulator with the square (phase 1 and 2),
//      unless a camera file is given (the report says which camera was used);
//   2. go to the goal (or explore), mapping, replanning and stopping for the walking person;
//   3. kidnapped: the robot is carried to an unknown pose, builds a fresh local map, localizes
//      against the map built so far and reaches a second goal;
//   4. outputs in DIR: map.yaml + map.pgm, map.png, trajectory.csv, report.json.
//
// The report's figures are measured against the simulator's ground truth: the true pose, the
// collision counter and the true map (sim::RasterizeWorld) with the same planner for the
// shortest path. The same runner drives the acceptance runs (many random goals per world).
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "floornav/app/config.h"
#include "floornav/camera/floor_camera.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/nav/grid_tools.h"

namespace floornav::app {

struct MissionOptions {
  std::string world = "office";          // "office", a world YAML or a ROS map YAML
  std::optional<Point2> goal;            // phase 2 goal (default: the world's first goal)
  std::optional<Point2> second_goal;     // phase 3 goal (default: the world's second goal)
  std::optional<std::string> goal_name;  // instead of goal: one of the world's named goals
  std::optional<std::string> second_goal_name;
  bool explore = false;                    // phase 2 explores instead of going to a goal
  std::string robot = "sim";               // "sim" or "p2os-sim"
  std::optional<std::string> camera_file;  // skip calibration, use this camera file
  std::string out_dir = "out/mission";
  // Non-empty: record the run here (camera frames with odometry, sonar, command, true pose;
  // docs/recording-format.md), for `floornav replay` and `floornav map --recording`.
  std::string record_dir;
  bool kidnap = true;  // run phase 3
  // Before the kidnapping, the robot may turn this much in place at the first goal; 0 = none
  // (the default: the pose tracker drifts in heading while the robot turns on the spot, about
  // 12 deg in one turn in the office's south-east room, and warps the map it is carried into).
  double look_around_rad = 0.0;
  // Then it surveys the room within this many simulated seconds (0 = none): it drives towards
  // the unmapped edges of the floor it has seen within 5 m of the goal (where the walls beyond
  // the mapping range are), one after the other, so that the room it will be carried within
  // is mapped. Reported as the phase "survey".
  double survey_s = 90.0;
  bool write_files = true;
  bool show_progress = true;
  double control_period_s = 0.1;   // one navigator cycle and simulator step
  int frame_every = 2;             // a camera frame every this many cycles
  double phase_timeout_s = 300.0;  // simulated seconds per driving phase
  std::uint64_t seed = 1;          // random goals and the kidnapping pose
  // A simulated calibration worse than this against the true camera is reported and replaced
  // by the exact camera (a wrong camera warps the map and the phases would test nothing else).
  double max_calibration_error_m = 0.05;
  double max_calibration_alpha_error_deg = 2.0;
};

struct PhaseReport {
  std::string name;
  bool reached = false;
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

// Runs the mission; writes DIR/* when options.write_files. Errors: bad world or camera file
// (kNotFound, kParse, kConfig), no reachable goal (kNoPath), output failures (kIo).
Expected<MissionReport> RunMission(const MissionOptions& options, const FloornavConfig& config);

// --- A real robot: the navigator on a Pioneer through P2OS, at real time ---

struct RobotMissionOptions {
  std::string device;  // serial device of the robot ("/dev/ttyUSB0")
  int baud = 9600;
  std::string camera_file;          // required: the calibrated camera (docs/real-robot.md)
  std::string camera_device = "0";  // OpenCV capture: a V4L2 index, /dev/videoN or a video file
  std::optional<Point2> goal;       // in the robot's start frame (x forward, y left)
  bool explore = false;
  double control_period_s = 0.1;
  double timeout_s = 300.0;
  std::string out_dir = "out/robot";
  std::string record_dir;  // non-empty: record frames, odometry, sonar and commands here
  bool show_progress = true;
};

struct RobotMissionReport {
  bool reached = false;
  std::string status;
  double time_s = 0.0;
  double distance_m = 0.0;  // from odometry
  int frames = 0;
  double median_cycle_ms = 0.0;
  std::string robot_name;
};
nlohmann::json ToJson(const RobotMissionReport& report);

// Connects to the robot, drives to the goal (or explores) and writes DIR/map.yaml, map.png,
// trajectory.csv (estimated poses only) and report.json. Stops the robot on every exit path.
Expected<RobotMissionReport> RunRobotMission(const RobotMissionOptions& options,
                                             const FloornavConfig& config);

// --- Acceptance: many random reachable goals per world ---

struct AcceptanceOptions {
  std::vector<std::string> worlds = {"office"};
  int goals_per_world = 20;
  double min_goal_distance_m = 2.0;
  double max_goal_distance_m = 12.0;
  double goal_timeout_s = 200.0;  // simulated seconds per goal
  double control_period_s = 0.1;
  int frame_every = 2;
  std::uint64_t seed = 1;
  bool show_progress = true;
  std::string robot = "sim";
  std::string out_dir;  // when set: map-WORLD.png (final map, trajectories, goals) and
                        // trajectory-WORLD.csv (true and estimated poses, phase goalN) per world
  // false: every goal is its own trial from where the previous one ended (true pose known,
  // empty map); true: one run per world, the map and the pose estimate carry over from goal
  // to goal (odometry drift and map errors accumulate, one bad map fails the goals after it).
  bool keep_map = false;
};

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

// Each world: the robot starts at the world's start (pose known), then drives to one random
// goal after the other (reachable in the true map, between min and max distance from where it
// stands), with a fresh map for each goal unless keep_map. A goal counts as reached when the
// navigator says so and the robot truly stands within 0.5 m of it; not reached in time or
// failed counts as failed.
Expected<AcceptanceReport> RunAcceptance(const AcceptanceOptions& options,
                                         const FloornavConfig& config);

}  // namespace floornav::app
