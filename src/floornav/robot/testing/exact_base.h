// An exact differential drive behind RobotBase, for tests: velocity commands take effect at once,
// Step() integrates them without slip or noise, and the sonar reports fixed ranges.
#pragma once

#include <utility>
#include <vector>

#include "floornav/core/geometry.h"
#include "floornav/robot/robot_base.h"

namespace floornav::robot::testing {

class ExactBase final : public RobotBase {
 public:
  // `sonar_ranges_m`: what ReadSonar() reports, one range per transducer (default: 16 that
  // echo nothing within the sonar's range).
  explicit ExactBase(std::vector<double> sonar_ranges_m = std::vector<double>(16, 5.0))
      : sonar_ranges_m_(std::move(sonar_ranges_m)) {}

  Expected<void> SetVelocity(double v, double w) override {
    v_ = v;
    w_ = w;
    return {};
  }
  Expected<void> Stop() override { return SetVelocity(0, 0); }
  Expected<Odometry> ReadOdometry() override { return Odometry{Timestamp{0}, pose_, v_, w_}; }
  Expected<SonarScan> ReadSonar() override {
    SonarScan scan;
    scan.ranges_m = sonar_ranges_m_;
    return scan;
  }
  const std::vector<SonarTransducer>& SonarLayout() const override { return layout_; }

  // Drives `dt` seconds at the commanded velocity (an arc in the base frame).
  void Step(double dt) { pose_ = pose_ * Pose2{v_ * dt, 0, w_ * dt}; }
  double v() const { return v_; }
  double w() const { return w_; }
  const Pose2& pose() const { return pose_; }

 private:
  double v_ = 0, w_ = 0;
  Pose2 pose_;
  std::vector<double> sonar_ranges_m_;
  std::vector<SonarTransducer> layout_;
};

}  // namespace floornav::robot::testing
