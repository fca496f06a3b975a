// `--robot p2os-sim`: a simulated base behind the P2OS emulator, reached through floornav's
// real P2OS driver over an in-process byte link. Everything the navigator sends and reads
// crosses the wire protocol, so a simulated mission exercises the same driver code as a
// Pioneer on a serial port.
#pragma once

#include <memory>

#include "floornav/core/clock.h"
#include "floornav/robot/p2os_robot.h"
#include "floornav/sim/p2os_emulator.h"

namespace floornav::sim {

class P2osSimRobot final : public robot::RobotBase {
 public:
  // `base` (normally the Simulator) and `clock` (the simulation clock) must outlive this.
  // Connects at once: the handshake runs on `clock` time, advanced by `advance_while_connecting`
  // (which should step the simulation).
  static Expected<std::unique_ptr<P2osSimRobot>> Create(
      robot::RobotBase& base, const Clock& clock,
      const std::function<void()>& advance_while_connecting, P2osEmulatorOptions emulator = {},
      robot::P2osOptions driver = {});

  // Lets the emulator read commands and send its SIPs; call after every simulation step.
  Expected<void> Pump();

  Expected<void> SetVelocity(double linear_mps, double angular_radps) override;
  Expected<void> Stop() override;
  Expected<robot::Odometry> ReadOdometry() override;
  Expected<robot::SonarScan> ReadSonar() override;
  const std::vector<robot::SonarTransducer>& SonarLayout() const override;

  const robot::P2osRobot& driver() const { return *driver_; }
  const P2osEmulator& emulator() const { return *emulator_; }

 private:
  P2osSimRobot(const Clock& clock) : clock_(clock) {}
  const Clock& clock_;
  std::unique_ptr<robot::FdByteLink> robot_end_;
  std::unique_ptr<P2osEmulator> emulator_;
  std::unique_ptr<robot::P2osRobot> driver_;
};

}  // namespace floornav::sim
