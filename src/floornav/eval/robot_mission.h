// A real robot: the navigator on a Pioneer through P2OS, at real time, with a real camera. No
// ground truth: the report has what the robot itself knows (odometry, the navigator's word,
// the link's counters).
//
// Link outages: while the P2OS driver resynchronises a lost link, the navigator holds (it is
// paused and gets no frames, no sonar and no new odometry, so nothing stale enters the map;
// the only command is STOP). When the robot answers again within max_outage_s the mission
// resumes where it was (the driver keeps odometry continuous across the reconnect); a longer
// outage ends the mission with a status naming it, the robot's own watchdog having stopped
// the motors.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/eval/rig.h"
#include "floornav/eval/run_config.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/robot/p2os_robot.h"
#include "floornav/robot/robot_base.h"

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
  double max_outage_s = 10.0;  // a lost link is waited for this long, then the mission ends
  std::string record_dir;      // non-empty: record frames, odometry, sonar and commands here
};

// A time the link was down: from the last SIP before it to the cycle that saw the robot back
// (or to the end of the mission when it never came back).
struct LinkOutage {
  double start_s = 0.0;  // since the run started
  double duration_s = 0.0;
  bool recovered = false;
};

// The P2OS link over the run (P2osStats, with rates over the run's time).
struct RobotLinkReport {
  int baud = 0;
  long long packets = 0;
  long long bytes_received = 0;
  long long bytes_sent = 0;
  int checksum_errors = 0;
  int checksum_storms = 0;  // seconds with as many bad checksums as good packets, or more
  int skipped_bytes = 0;
  int resyncs = 0;
  int odometry_rebases = 0;
  int sips = 0;
  double sip_rate_hz = 0.0;
  long long sonar_readings = 0;
  double sonar_rate_hz = 0.0;  // full sonar rings per second (readings / transducers / time)
  double link_load = 0.0;      // received bits (10 per byte on the wire) per second / baud
  std::vector<LinkOutage> outages;
};

struct RobotMissionReport {
  bool reached = false;
  std::string status;
  double time_s = 0.0;
  double distance_m = 0.0;  // from odometry
  int frames = 0;
  double median_cycle_ms = 0.0;
  std::string robot_name;
  RobotLinkReport link;
};
nlohmann::json ToJson(const RobotLinkReport& link);
nlohmann::json ToJson(const RobotMissionReport& report);

// One control cycle's raw readings from the robot (the companion of the trajectory rows):
// the driver's odometry and the sonar ring, or link_up = false while the link was down.
struct RobotSensorRow {
  double time_s = 0.0;
  bool link_up = true;
  robot::Odometry odometry;
  std::vector<double> sonar_m;
};

// What the output files show of a run that got going, and how it ended.
struct RobotMissionRun {
  RobotMissionReport report;
  mapping::OccupancyGrid map;
  std::vector<TrajectoryRow> rows;  // estimated poses only (true_pose = estimated)
  std::vector<Pose2> trajectory;    // the navigator's estimated trajectory
  std::vector<Point2> path;         // its last planned path
  std::vector<Point2> goals;
  Pose2 robot;                          // its final pose estimate
  double robot_radius_m = 0.0;          // the disc it is drawn as: BoundingRadiusM of the footprint
  std::vector<RobotSensorRow> sensors;  // one per cycle, raw odometry and sonar
  Expected<void> outcome;               // the error that stopped the run (the robot, the link)
};

// What a mission drives: a connected driver, the camera, the clock, and how to wait for the
// next cycle (sleep on hardware; step the emulator and a manual clock in tests). All must
// outlive the call.
struct RobotMissionIo {
  const Clock& clock;
  robot::P2osRobot& base;
  robot::CameraSource& camera;
  std::function<void(Timestamp until)> wait_until;
  int baud = 0;  // the link's, for the link load in the report (0: not reported)
};

// The mission proper on a connected robot: drives to the goal (or explores) until reached,
// failed, the timeout, an outage over max_outage_s or Ctrl-C / SIGTERM (core/stop_signals.h);
// stops the robot on every exit path. Errors before driving (the recorder) are returned; an
// error while driving is the run's outcome.
Expected<RobotMissionRun> DriveRobotMission(const RobotMissionOptions& options,
                                            const RunConfig& config,
                                            const camera::FloorCamera& camera, RobotMissionIo& io,
                                            bool show_progress);

// Connects to the robot, drives to the goal (or explores) until reached, failed, the timeout or
// Ctrl-C / SIGTERM; stops the robot on every exit path. Errors before driving (the camera
// file, the serial port, the camera) are returned; an error while driving ends the run and is
// its outcome, the run's figures kept.
Expected<RobotMissionRun> RunRobotMission(const RobotMissionOptions& options,
                                          const RunConfig& config, bool show_progress);

}  // namespace floornav::eval
