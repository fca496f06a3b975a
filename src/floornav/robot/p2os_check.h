// `floornav robot check`: what a user verifies before the first mission on a Pioneer. On a
// connected P2OS driver it reads the configuration packet (identity, firmware, watchdog),
// measures the SIP rate and the link load at the baud rate, samples odometry and sonar live,
// and (optionally) drives a short distance forward and back to compare the odometry with the
// command. It finds problems; the command prints them and sets the exit code.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "floornav/core/clock.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/robot/p2os_robot.h"

namespace floornav::robot {

struct P2osCheckOptions {
  int baud = 9600;               // the link's, for its load
  double seconds = 3.0;          // live readings for this long
  double sample_period_s = 0.5;  // one printed sample this often
  double config_wait_s = 2.0;    // how long to wait for the configuration packet
  bool drive = false;            // drive forward and back
  double drive_distance_m = 0.2;
  double drive_speed_mps = 0.1;
  double max_drive_error = 0.25;  // measured speed off the command by more: a problem
  double busy_link_load = 0.8;    // a link fuller than this is warned about
  double min_sip_rate_hz = 5.0;   // fewer SIPs than this: a problem
};

struct P2osCheckSample {
  double time_s = 0.0;  // since the check started
  Odometry odometry;
  std::vector<double> sonar_m;
};

struct P2osDriveCheck {
  double commanded_m = 0.0;  // each way
  double commanded_mps = 0.0;
  double forward_m = 0.0;        // odometry: how far it went before it stopped
  double measured_mps = 0.0;     // odometry speed while cruising forward
  double back_to_start_m = 0.0;  // odometry distance from the start after coming back
  double speed_error = 0.0;      // |measured - commanded| / commanded
};

struct P2osCheckReport {
  std::string device;
  int baud = 0;
  p2os::RobotIdentity identity;
  std::optional<p2os::RobotConfig> config;
  double battery_v = 0.0;
  double measured_s = 0.0;  // the live readings' duration
  double sip_rate_hz = 0.0;
  double bytes_per_s = 0.0;  // from the robot
  double link_load = 0.0;    // 10 bits a byte on the wire, over the baud rate
  std::vector<P2osCheckSample> samples;
  std::optional<P2osDriveCheck> drive;
  std::vector<std::string> problems;  // the robot is not ready: the command fails (exit 3)
  std::vector<std::string> warnings;  // worth knowing, not failing
};

// Runs the check on a connected driver. `between` runs between services (sleeps on hardware);
// `on_sample` sees each live sample as it is taken (the command prints it). Errors: the link
// broke or stopped answering (the check cannot go on).
Expected<P2osCheckReport> RunP2osCheck(
    P2osRobot& robot, const Clock& clock, const P2osCheckOptions& options,
    const std::function<void()>& between,
    const std::function<void(const P2osCheckSample&)>& on_sample);

}  // namespace floornav::robot
