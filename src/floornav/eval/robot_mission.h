// A real robot: the navigator on a Pioneer through P2OS, at real time, with a real camera. No
// ground truth: the report has what the robot itself knows (odometry, the navigator's word).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/eval/rig.h"
#include "floornav/eval/run_config.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::eval {

struct RobotMissionOptions {
  std::string device;  // serial device of the robot ("/dev/ttyUSB0")
  int baud = 9600;
  std::string camera_file;          // required: the calibrated camera (docs/real-robot.md)
  std::string camera_device = "0";  // OpenCV capture: a V4L2 index, /dev/videoN or a video file
  std::optional<Point2> goal;       // in the robot's start frame (x forward, y left)
  bool explore = false;
  double control_period_s = 0.1;
  double timeout_s = 300.0;
  std::string record_dir;  // non-empty: record frames, odometry, sonar and commands here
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

// What the output files show of a run that got going, and how it ended.
struct RobotMissionRun {
  RobotMissionReport report;
  mapping::OccupancyGrid map;
  std::vector<TrajectoryRow> rows;  // estimated poses only (true_pose = estimated)
  std::vector<Pose2> trajectory;    // the navigator's estimated trajectory
  std::vector<Point2> path;         // its last planned path
  std::vector<Point2> goals;
  Pose2 robot;                  // its final pose estimate
  double robot_radius_m = 0.0;  // the disc it is drawn as: BoundingRadiusM of the footprint
  Expected<void> outcome;       // the error that stopped the run (the robot, the link)
};

// Connects to the robot, drives to the goal (or explores) until reached, failed, the timeout or
// Ctrl-C; stops the robot on every exit path. Errors before driving (the camera file, the
// serial port, the camera) are returned; an error while driving ends the run and is its
// outcome, the run's figures kept.
Expected<RobotMissionRun> RunRobotMission(const RobotMissionOptions& options,
                                          const RunConfig& config, bool show_progress);

}  // namespace floornav::eval
