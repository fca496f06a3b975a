// The robot side of the P2OS/ARCOS protocol, in front of any RobotBase (normally the
// simulator), so floornav's real P2OS driver runs in every simulated mission
// (`--robot p2os-sim`) and can be tested against faults a real serial link shows.
//
// It answers SYNC0/1/2 with the robot's identity, OPEN starts the SIP stream (every 100 ms of
// the time given to Service) with odometry counted from zero in robot units (wrapping 15-bit
// position counters) and the sonar ring, ENABLE gates the motors, VEL/RVEL/VEL2/STOP drive
// them, a 2 s command watchdog stops them (it keeps running while the link is down, as the
// robot's firmware does), CONFIG answers with the configuration packet, CLOSE ends the session.
// With a gyro (has_gyro), GYRO 1 makes every SIP followed by a GYROpac of the base's yaw rate,
// one reading per 25 ms since the last.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <random>

#include "floornav/core/clock.h"
#include "floornav/robot/byte_link.h"
#include "floornav/robot/p2os_protocol.h"
#include "floornav/robot/robot_base.h"

namespace floornav::sim {

struct P2osEmulatorOptions {
  robot::p2os::RobotIdentity identity{"floornav-sim", "Pioneer", "p3dx"};
  double sip_period_s = 0.1;
  double watchdog_s = 2.0;
  // Faults, for driver tests:
  bool start_open = false;           // still open from an earlier session: streams SIPs at once
  int corrupt_every_nth_packet = 0;  // flip a checksum bit in every Nth packet sent (0: never)
  int garbage_bytes_per_packet = 0;  // random bytes written before each packet
  int max_bytes_per_service = 0;     // split writes: at most this many bytes per Service (0: all)
  double silent_from_s = -1;         // the link goes silent (nothing read or sent) from here...
  double silent_for_s = 0;           // ...for this long
  bool reset_after_silence = false;  // after the silence the robot behaves as power-cycled
  // Odometry counters restart from zero on every OPEN (as ARCOS does); false: they keep
  // counting from the first session's origin.
  bool reset_odometry_on_open = true;
  bool has_gyro = false;  // an analog gyro (GyroType 1 in the configuration packet)
  // The configuration packet CONFIG is answered with; none: one made from the identity, the
  // SIP period and the watchdog. A given one also sets the watchdog (watchdog_ms, 0: off).
  std::optional<robot::p2os::RobotConfig> config;
  std::uint64_t seed = 1;
};

// The configuration packet of an emulated robot with these options (when none is given).
robot::p2os::RobotConfig DefaultEmulatorConfig(const P2osEmulatorOptions& options);

struct P2osEmulatorStats {
  int commands = 0;
  int sips_sent = 0;
  int bad_checksums_received = 0;
  int sessions_opened = 0;
  int watchdog_stops = 0;
};

class P2osEmulator {
 public:
  // `base` must outlive the emulator; it receives the velocity commands and provides odometry
  // and sonar.
  P2osEmulator(robot::RobotBase& base, P2osEmulatorOptions options);

  // Reads what the driver sent on `link`, answers, and sends a SIP when one is due at `now`.
  Expected<void> Service(Timestamp now, robot::ByteLink& link);
  // The link goes silent (nothing read or sent) from `from` for `seconds`, as a loose
  // connector does; the robot's watchdog goes on.
  void DropLink(Timestamp from, double seconds);
  // From now on every Nth packet sent has a bad checksum (0: none), as on a noisy cable.
  void SetCorruption(int every_nth_packet) { options_.corrupt_every_nth_packet = every_nth_packet; }
  const P2osEmulatorStats& stats() const { return stats_; }
  // Bytes queued for the driver and not yet written.
  std::size_t queued_bytes() const { return outgoing_.size(); }
  bool is_open() const { return state_ == State::kOpen; }
  bool motors_enabled() const { return motors_enabled_; }

 private:
  enum class State { kWaitSync0, kWaitSync1, kWaitSync2, kSynced, kOpen };
  Expected<void> Handle(const std::vector<std::uint8_t>& payload, Timestamp now);
  Expected<void> Open(Timestamp now);
  void Queue(std::vector<std::uint8_t> packet);
  Expected<void> SendSip(Timestamp now);
  void SendGyro(Timestamp now, double angular_radps);
  Expected<void> ApplyVelocity();
  Expected<void> RunWatchdog(Timestamp now);

  robot::RobotBase& base_;
  P2osEmulatorOptions options_;
  robot::p2os::RobotProfile profile_;
  robot::p2os::RobotConfig config_;
  State state_ = State::kWaitSync0;
  robot::p2os::PacketParser parser_;
  std::deque<std::uint8_t> outgoing_;
  std::mt19937_64 rng_;
  P2osEmulatorStats stats_;
  int packets_sent_ = 0;
  bool motors_enabled_ = false;
  bool sonar_enabled_ = true;
  bool was_silent_ = false;
  double linear_mps_ = 0;
  double angular_radps_ = 0;
  Timestamp next_sip_{0};
  Timestamp last_command_{0};
  Pose2 T_odom_session_;  // the base's odometry pose the counters count from
  bool ever_opened_ = false;
  bool gyro_streaming_ = false;
  Timestamp last_gyro_{0};  // the time up to which gyro readings were sent
};

}  // namespace floornav::sim
