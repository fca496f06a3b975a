#include "floornav/sim/p2os_sim_robot.h"

namespace floornav::sim {

Expected<std::unique_ptr<P2osSimRobot>> P2osSimRobot::Create(
    robot::RobotBase& base, const Clock& clock,
    const std::function<void()>& advance_while_connecting, P2osEmulatorOptions emulator,
    robot::P2osOptions driver) {
  auto pair = robot::MakeLinkPair();
  if (!pair) return tl::unexpected(pair.error());
  std::unique_ptr<P2osSimRobot> robot(new P2osSimRobot(clock));
  robot->robot_end_ = std::move(pair->second);
  robot->emulator_ = std::make_unique<P2osEmulator>(base, std::move(emulator));
  robot->driver_ = std::make_unique<robot::P2osRobot>(std::move(pair->first), clock, driver);
  P2osSimRobot* self = robot.get();
  Expected<void> pump_status;
  auto connected = robot->driver_->Connect(FromSeconds(10), [&] {
    if (advance_while_connecting) advance_while_connecting();
    if (pump_status) pump_status = self->Pump();
  });
  if (!pump_status) return tl::unexpected(pump_status.error());
  if (!connected) return tl::unexpected(connected.error());
  return robot;
}

Expected<void> P2osSimRobot::Pump() {
  if (auto ok = emulator_->Service(clock_.Now(), *robot_end_); !ok) return ok;
  return driver_->Service();
}

Expected<void> P2osSimRobot::SetVelocity(double linear_mps, double angular_radps) {
  if (auto ok = driver_->SetVelocity(linear_mps, angular_radps); !ok) return ok;
  // Deliver the command now, as a serial link would within a few milliseconds.
  return emulator_->Service(clock_.Now(), *robot_end_);
}

Expected<void> P2osSimRobot::Stop() {
  if (auto ok = driver_->Stop(); !ok) return ok;
  return emulator_->Service(clock_.Now(), *robot_end_);
}

Expected<robot::Odometry> P2osSimRobot::ReadOdometry() {
  if (auto ok = Pump(); !ok) return tl::unexpected(ok.error());
  return driver_->ReadOdometry();
}

Expected<robot::SonarScan> P2osSimRobot::ReadSonar() {
  if (auto ok = Pump(); !ok) return tl::unexpected(ok.error());
  return driver_->ReadSonar();
}

const std::vector<robot::SonarTransducer>& P2osSimRobot::SonarLayout() const {
  return driver_->SonarLayout();
}

}  // namespace floornav::sim
