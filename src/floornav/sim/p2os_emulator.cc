#include "floornav/sim/p2os_emulator.h"

#include <cmath>

namespace floornav::sim {

namespace p2os = robot::p2os;
using p2os::Command;

p2os::RobotConfig DefaultEmulatorConfig(const P2osEmulatorOptions& options) {
  p2os::RobotConfig c;
  c.type = options.identity.robot_class;
  c.subtype = options.identity.subclass;
  c.serial_number = "EMU0001";
  c.name = options.identity.name;
  c.rot_vel_top = 300;
  c.trans_vel_top = 1500;
  c.rot_vel_max = 100;
  c.trans_vel_max = 750;
  c.sip_cycle_ms = static_cast<std::uint8_t>(std::lround(options.sip_period_s * 1000));
  c.watchdog_ms = static_cast<std::uint16_t>(std::lround(options.watchdog_s * 1000));
  c.low_battery_decivolts = 115;
  c.shutdown_decivolts = 110;
  c.firmware_version = "floornav-emulator 1.0";
  c.gyro_type = options.has_gyro ? 1 : 0;
  return c;
}

P2osEmulator::P2osEmulator(robot::RobotBase& base, P2osEmulatorOptions options)
    : base_(base), options_(std::move(options)), rng_(options_.seed) {
  auto profile = p2os::ProfileFor(options_.identity.subclass);
  profile_ = profile ? *profile : p2os::RobotProfile{};
  config_ = options_.config ? *options_.config : DefaultEmulatorConfig(options_);
  if (options_.config) options_.watchdog_s = options_.config->watchdog_ms / 1000.0;
  if (options_.start_open) {
    state_ = State::kOpen;
    ++stats_.sessions_opened;
  }
}

void P2osEmulator::Queue(std::vector<std::uint8_t> packet) {
  ++packets_sent_;
  if (options_.corrupt_every_nth_packet > 0 &&
      packets_sent_ % options_.corrupt_every_nth_packet == 0) {
    packet.back() ^= 0x01;
  }
  for (int i = 0; i < options_.garbage_bytes_per_packet; ++i) {
    outgoing_.push_back(static_cast<std::uint8_t>(rng_() % 0xF0));
  }
  outgoing_.insert(outgoing_.end(), packet.begin(), packet.end());
}

Expected<void> P2osEmulator::ApplyVelocity() {
  if (!motors_enabled_) return base_.SetVelocity(0, 0);
  return base_.SetVelocity(linear_mps_, angular_radps_);
}

Expected<void> P2osEmulator::Open(Timestamp now) {
  state_ = State::kOpen;
  ++stats_.sessions_opened;
  motors_enabled_ = false;
  gyro_streaming_ = false;
  linear_mps_ = angular_radps_ = 0;
  next_sip_ = now;
  last_command_ = now;
  auto odometry = base_.ReadOdometry();
  if (!odometry) return tl::unexpected(odometry.error());
  // Odometry restarts from zero on a new session (unless configured to keep counting).
  if (options_.reset_odometry_on_open || !ever_opened_) T_odom_session_ = odometry->T_odom_base;
  ever_opened_ = true;
  return ApplyVelocity();
}

Expected<void> P2osEmulator::Handle(const std::vector<std::uint8_t>& payload, Timestamp now) {
  auto command = p2os::DecodeCommand(payload);
  if (!command) return {};  // a real robot ignores malformed commands
  ++stats_.commands;
  const int number = command->number;
  const int arg = command->int_argument.value_or(0);
  switch (state_) {
    case State::kWaitSync0:
    case State::kWaitSync1:
    case State::kWaitSync2:
    case State::kSynced:
      if (number == 0) {
        Queue(p2os::EncodeCommand(Command::kSync0));
        state_ = State::kWaitSync1;
      } else if (number == 1 && state_ == State::kWaitSync1) {
        Queue(p2os::EncodeCommand(Command::kSync1));
        state_ = State::kWaitSync2;
      } else if (number == 2 && state_ == State::kWaitSync2) {
        Queue(p2os::EncodeSync2Reply(options_.identity));
        state_ = State::kSynced;
      } else if (number == 1 && state_ == State::kSynced) {
        return Open(now);
      }
      return {};
    case State::kOpen:
      break;
  }
  last_command_ = now;
  switch (static_cast<Command>(number)) {
    case Command::kClose:
      state_ = State::kWaitSync0;
      motors_enabled_ = false;
      linear_mps_ = angular_radps_ = 0;
      return ApplyVelocity();
    case Command::kEnable:
      motors_enabled_ = arg != 0;
      return ApplyVelocity();
    case Command::kSonar:
      sonar_enabled_ = arg != 0;
      return {};
    case Command::kGyro:
      gyro_streaming_ = options_.has_gyro && arg != 0;
      last_gyro_ = now;
      return {};
    case Command::kVel:
      linear_mps_ = arg / 1000.0;
      return ApplyVelocity();
    case Command::kRvel:
      angular_radps_ = DegToRad(arg);
      return ApplyVelocity();
    case Command::kVel2: {
      const auto raw = static_cast<std::uint16_t>(std::abs(arg));
      const double right = static_cast<std::int8_t>(raw & 0xFF) * profile_.vel2_m_per_unit;
      const double left = static_cast<std::int8_t>(raw >> 8) * profile_.vel2_m_per_unit;
      linear_mps_ = 0.5 * (left + right);
      angular_radps_ = (right - left) / profile_.wheel_base_m;
      return ApplyVelocity();
    }
    case Command::kConfig:
      Queue(p2os::EncodeConfigPacket(config_));
      return {};
    case Command::kStop:
    case Command::kEStop:
      linear_mps_ = angular_radps_ = 0;
      return ApplyVelocity();
    default:
      return {};  // PULSE and the commands floornav does not use only feed the watchdog
  }
}

Expected<void> P2osEmulator::SendSip(Timestamp now) {
  auto odometry = base_.ReadOdometry();
  if (!odometry) return tl::unexpected(odometry.error());
  const Pose2 session = Inverse(T_odom_session_) * odometry->T_odom_base;
  p2os::Sip sip;
  const auto to_units = [&](double m) {
    return static_cast<long long>(std::llround(m / profile_.dist_conv_m_per_unit));
  };
  sip.x_raw = static_cast<std::uint16_t>(to_units(session.x) & 0x7FFF);
  sip.y_raw = static_cast<std::uint16_t>(to_units(session.y) & 0x7FFF);
  sip.theta_raw =
      static_cast<std::int16_t>(std::lround(session.yaw_rad / profile_.angle_conv_rad_per_unit));
  const double half_base = 0.5 * profile_.wheel_base_m;
  sip.left_vel = static_cast<std::int16_t>(
      std::lround((odometry->linear_mps - odometry->angular_radps * half_base) /
                  profile_.vel_conv_mps_per_unit));
  sip.right_vel = static_cast<std::int16_t>(
      std::lround((odometry->linear_mps + odometry->angular_radps * half_base) /
                  profile_.vel_conv_mps_per_unit));
  sip.motors_moving =
      std::abs(odometry->linear_mps) > 1e-3 || std::abs(odometry->angular_radps) > 1e-3;
  sip.battery_decivolts = 130;
  sip.flags = motors_enabled_ ? 0x0001 : 0;
  if (sonar_enabled_) {
    auto sonar = base_.ReadSonar();
    if (!sonar) return tl::unexpected(sonar.error());
    for (std::size_t i = 0; i < sonar->ranges_m.size() && i < 32; ++i) {
      const double mm =
          std::clamp(sonar->ranges_m[i] / profile_.range_conv_m_per_unit, 0.0, 65535.0);
      sip.sonar.push_back({static_cast<int>(i), static_cast<std::uint16_t>(mm)});
    }
  }
  Queue(p2os::EncodePacket(p2os::EncodeSipPayload(sip)));
  ++stats_.sips_sent;
  if (gyro_streaming_) SendGyro(now, odometry->angular_radps);
  return {};
}

void P2osEmulator::SendGyro(Timestamp now, double angular_radps) {
  const Duration sample = FromSeconds(p2os::kGyroSamplePeriodS);
  std::vector<p2os::GyroReading> readings;
  while (last_gyro_ + sample <= now && readings.size() < 40) {
    readings.push_back(p2os::GyroReadingFor(angular_radps, profile_.gyro_scaler, 30));
    last_gyro_ += sample;
  }
  if (last_gyro_ + sample <= now) last_gyro_ = now;  // a long gap: the samples are lost
  if (!readings.empty()) Queue(p2os::EncodePacket(p2os::EncodeGyroPayload(readings)));
}

Expected<void> P2osEmulator::RunWatchdog(Timestamp now) {
  if (state_ != State::kOpen || options_.watchdog_s <= 0 || !motors_enabled_) return {};
  if (ToSeconds(now - last_command_) <= options_.watchdog_s) return {};
  if (linear_mps_ == 0 && angular_radps_ == 0) return {};
  ++stats_.watchdog_stops;
  linear_mps_ = angular_radps_ = 0;
  return ApplyVelocity();
}

void P2osEmulator::DropLink(Timestamp from, double seconds) {
  options_.silent_from_s = ToSeconds(from);
  options_.silent_for_s = seconds;
}

Expected<void> P2osEmulator::Service(Timestamp now, robot::ByteLink& link) {
  const double t = ToSeconds(now);
  const bool silent = options_.silent_from_s >= 0 && t >= options_.silent_from_s &&
                      t < options_.silent_from_s + options_.silent_for_s;
  std::uint8_t buffer[512];
  while (true) {
    auto n = link.Read(buffer, Duration{0});
    if (!n) return tl::unexpected(n.error());
    if (*n == 0) break;
    if (silent) continue;  // bytes lost on a dead link
    const int bad_before = parser_.bad_checksums();
    for (const auto& payload : parser_.Feed({buffer, *n})) {
      if (auto ok = Handle(payload, now); !ok) return ok;
    }
    stats_.bad_checksums_received += parser_.bad_checksums() - bad_before;
  }
  if (silent) {
    was_silent_ = true;
    return RunWatchdog(now);
  }
  if (was_silent_) {
    was_silent_ = false;
    if (options_.reset_after_silence) {
      state_ = State::kWaitSync0;
      motors_enabled_ = false;
      linear_mps_ = angular_radps_ = 0;
      outgoing_.clear();
      if (auto ok = ApplyVelocity(); !ok) return ok;
    }
  }
  if (state_ == State::kOpen) {
    if (auto ok = RunWatchdog(now); !ok) return ok;
    if (now >= next_sip_) {
      if (auto ok = SendSip(now); !ok) return ok;
      // A fixed cycle, as the firmware keeps; a service later than a whole period restarts it.
      const Duration period = FromSeconds(options_.sip_period_s);
      next_sip_ = now - next_sip_ < period ? next_sip_ + period : now + period;
    }
  }
  std::size_t budget = options_.max_bytes_per_service > 0
                           ? static_cast<std::size_t>(options_.max_bytes_per_service)
                           : outgoing_.size();
  budget = std::min(budget, outgoing_.size());
  if (budget > 0) {
    std::vector<std::uint8_t> chunk(outgoing_.begin(),
                                    outgoing_.begin() + static_cast<std::ptrdiff_t>(budget));
    outgoing_.erase(outgoing_.begin(), outgoing_.begin() + static_cast<std::ptrdiff_t>(budget));
    if (auto ok = link.Write(chunk); !ok) return ok;
  }
  return {};
}

}  // namespace floornav::sim
