// The seams between floornav and a robot: a differential-drive base with odometry and a sonar
// ring, and a camera. Implementations: the simulator (sim/), the P2OS/ARCOS serial driver for
// Pioneer bases (robot/p2os_*), recordings (robot/recording_*), OpenCV capture.
//
// Calls never block longer than the implementation's timeout; every failure is an Error
// (kTimeout, kProtocol, kIo), never an exception.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "floornav/core/clock.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"

namespace floornav::robot {

struct Odometry {
  Timestamp stamp{0};
  Pose2 T_odom_base;           // dead-reckoned pose; drifts, never corrected by floornav
  double linear_mps = 0.0;     // measured forward speed
  double angular_radps = 0.0;  // measured yaw rate
  // A yaw-rate gyro, when the base has one: its integrated heading (arbitrary zero, bias and
  // scale error uncorrected) and its last rate reading.
  std::optional<double> gyro_yaw_rad = std::nullopt;
  std::optional<double> gyro_yaw_rate_radps = std::nullopt;
};

struct SonarTransducer {
  Pose2 T_base_sonar;  // mount pose; the beam points along the sonar's +x
};

struct SonarScan {
  Timestamp stamp{0};
  std::vector<double> ranges_m;  // one per transducer, max_range_m when nothing echoed
  double min_range_m = 0.1;
  double max_range_m = 5.0;
  double beam_width_rad = 0.26;  // full cone angle
};

class RobotBase {
 public:
  virtual ~RobotBase() = default;
  // Commands a forward and a yaw rate; the base applies its own acceleration limits.
  virtual Expected<void> SetVelocity(double linear_mps, double angular_radps) = 0;
  virtual Expected<void> Stop() = 0;
  virtual Expected<Odometry> ReadOdometry() = 0;
  virtual Expected<SonarScan> ReadSonar() = 0;
  virtual const std::vector<SonarTransducer>& SonarLayout() const = 0;
};

struct Frame {
  Timestamp stamp{0};
  cv::Mat bgr;  // CV_8UC3
};

class CameraSource {
 public:
  virtual ~CameraSource() = default;
  // The next frame; kNotFound at the end of a recording or video file.
  virtual Expected<Frame> Capture() = 0;
};

}  // namespace floornav::robot
