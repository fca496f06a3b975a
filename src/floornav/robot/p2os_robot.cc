#include "floornav/robot/p2os_robot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "floornav/core/log.h"

namespace floornav::robot {

using p2os::Command;

P2osRobot::P2osRobot(std::unique_ptr<ByteLink> link, const Clock& clock, P2osOptions options)
    : link_(std::move(link)), clock_(clock), options_(std::move(options)) {
  auto profile = p2os::ProfileFor(options_.profile.empty() ? "p3dx" : options_.profile);
  SetProfile(profile ? *profile : p2os::RobotProfile{});
  link_->SetWriteDeadline(FromSeconds(options_.write_deadline_s));
  state_since_ = clock_.Now();
}

P2osRobot::~P2osRobot() {
  if (state_ == State::kConnected) {
    (void)Send(p2os::EncodeCommand(Command::kStop));
    (void)Send(p2os::EncodeCommand(Command::kClose));
  }
}

const P2osStats& P2osRobot::stats() const {
  stats_.bad_checksums = parser_.bad_checksums();
  stats_.skipped_bytes = parser_.skipped_bytes();
  return stats_;
}

void P2osRobot::SetProfile(const p2os::RobotProfile& profile) {
  profile_ = profile;
  unwrapper_ = p2os::OdometryUnwrapper(profile_);
  layout_.clear();
  for (const auto& pose : profile_.sonar_poses) layout_.push_back({pose});
  ranges_m_.assign(layout_.size(), options_.sonar_max_range_m);
}

Expected<void> P2osRobot::Send(const std::vector<std::uint8_t>& packet) {
  if (broken_) return {};  // lost with the device; TryReopen() brings the link back
  last_sent_ = clock_.Now();
  if (auto ok = link_->Write(packet); !ok) return LinkFailed(ok.error());
  writes_failing_ = false;
  stats_.bytes_sent += static_cast<long long>(packet.size());
  return {};
}

Expected<void> P2osRobot::LinkFailed(const Error& error) {
  const Timestamp now = clock_.Now();
  if (error.code == ErrorCode::kTimeout) {
    ++stats_.write_timeouts;
    writes_failing_ = true;
  } else if (error.code == ErrorCode::kIo) {
    // A device that broke may be back at once (a glitch) or after a while (replugged); a link
    // that cannot be reopened is gone for good, and that is the caller's to report.
    auto reopened = link_->Reopen();
    if (!reopened && reopened.error().code == ErrorCode::kUnsupported) return tl::unexpected(error);
    ++stats_.link_breaks;
    last_reopen_ = now;
    broken_ = !reopened;
    if (reopened) ++stats_.reopens;
  } else {
    return tl::unexpected(error);
  }
  if (state_ == State::kConnected || error.message != last_failure_)
    spdlog::warn("p2os: {}; resynchronising", error.message);
  last_failure_ = error.message;
  if (state_ == State::kConnected) MarkLost(sips_this_connection_ > 0 ? last_sip_ : state_since_);
  // Resynchronise from SYNC0 at the next retry: writing again now would wait out another
  // deadline in this same call.
  state_ = State::kSync0;
  state_since_ = last_sync_sent_ = now;
  sips_this_connection_ = 0;
  return {};
}

Expected<void> P2osRobot::TryReopen(Timestamp now) {
  if (ToSeconds(now - last_reopen_) < options_.sync_retry_s) return {};
  last_reopen_ = now;
  if (!link_->Reopen()) return {};
  broken_ = false;
  ++stats_.reopens;
  spdlog::info("p2os: the serial device is back; synchronising");
  return StartSync();
}

Expected<void> P2osRobot::StartSync() {
  state_ = State::kSync0;
  state_since_ = last_sync_sent_ = clock_.Now();
  sips_this_connection_ = 0;
  return Send(p2os::EncodeCommand(Command::kSync0));
}

Expected<void> P2osRobot::Service() {
  const Timestamp now = clock_.Now();
  if (broken_) return TryReopen(now);
  std::uint8_t buffer[512];
  while (true) {
    auto n = link_->Read(buffer, Duration{0});
    if (!n) return LinkFailed(n.error());
    if (*n == 0) break;
    stats_.bytes_received += static_cast<long long>(*n);
    for (const auto& payload : parser_.Feed({buffer, *n})) {
      ++stats_.packets;
      bytes_at_last_packet_ = stats_.bytes_received;
      bad_checksums_at_last_packet_ = parser_.bad_checksums();
      link_failures_at_last_packet_ = stats_.write_timeouts + stats_.link_breaks;
      if (auto ok = HandlePacket(payload); !ok) return ok;
    }
  }
  WatchChecksums(now);
  const double since_sync = ToSeconds(now - last_sync_sent_);
  switch (state_) {
    case State::kSync0:
    case State::kSync1:
    case State::kSync2:
      if (since_sync > options_.sync_retry_s) {
        // Start over from SYNC0: a half-done handshake is not resumable.
        return StartSync();
      }
      break;
    case State::kClosingStale:
      if (ToSeconds(now - state_since_) > 0.2) return StartSync();
      break;
    case State::kConnected: {
      const Timestamp reference = sips_this_connection_ > 0 ? last_sip_ : state_since_;
      if (ToSeconds(now - reference) > options_.link_timeout_s) {
        NoteSilence(reference);
        return StartSync();
      }
      if (sips_this_connection_ > 0 && !lost_since_ &&
          ToSeconds(now - last_sip_) > options_.hold_after_s) {
        // Odometry is stale and commands may not arrive: stop now rather than at the link
        // timeout or the robot's watchdog; SIPs arriving again end the hold.
        lost_since_ = last_sip_;
        ++stats_.holds;
        spdlog::warn("p2os: no SIP for {:.2f} s: holding the robot (STOP) until the link answers",
                     ToSeconds(now - last_sip_));
        return Send(p2os::EncodeCommand(Command::kStop));
      }
      if (ToSeconds(now - last_sent_) > options_.keepalive_s) {
        return Send(p2os::EncodeCommand(Command::kPulse));
      }
      break;
    }
  }
  return {};
}

void P2osRobot::NoteSilence(Timestamp last_heard) {
  spdlog::warn("p2os: no data for {:.1f} s ({}); resynchronising",
               ToSeconds(clock_.Now() - last_heard), DiagnoseSilence());
  MarkLost(last_heard);
}

void P2osRobot::MarkLost(Timestamp last_heard) {
  if (!lost_since_) lost_since_ = last_heard;
  reconnecting_ = unwrapper_.initialised();
  ++stats_.resyncs;
}

void P2osRobot::WatchChecksums(Timestamp now) {
  const double window_s = ToSeconds(now - window_start_);
  if (window_s < 1.0) return;
  const int bad = parser_.bad_checksums() - window_bad_checksums_;
  const long long good = stats_.packets - window_packets_;
  if (bad >= 5 && bad >= good) {
    ++stats_.checksum_storms;
    spdlog::warn(
        "p2os: checksum storm: {} bad packets and {} good in the last {:.1f} s (check for "
        "electrical noise on the cable, a second program reading the port, or a baud rate that "
        "is not the robot's)",
        bad, good, window_s);
  }
  window_start_ = now;
  window_bad_checksums_ = parser_.bad_checksums();
  window_packets_ = stats_.packets;
}

std::string P2osRobot::DiagnoseSilence() const {
  if (broken_) return last_failure_;
  if (writes_failing_)
    return fmt::format(
        "{}: the robot's packets arrive but the adapter takes no bytes to send (unplug the "
        "USB-serial adapter and plug it back in)",
        last_failure_);
  if (stats_.write_timeouts + stats_.link_breaks > link_failures_at_last_packet_)
    return last_failure_;
  const long long bytes = stats_.bytes_received - bytes_at_last_packet_;
  const int bad = parser_.bad_checksums() - bad_checksums_at_last_packet_;
  if (bad >= 3)
    return fmt::format(
        "checksum storm: {} packets with bad checksums and no good one since (check for "
        "electrical noise on the cable, a second program reading the same port, or a baud rate "
        "that is not the robot's)",
        bad);
  if (bytes > 0)
    return fmt::format(
        "{} bytes arrived but no P2OS packet: the baud rate is probably not the robot's (its "
        "HostBaud setting; try --baud 9600 or 38400)",
        bytes);
  if (stats_.sips > 0)
    return "nothing arrived from the robot since: check the cable and its connectors (a loose "
           "plug, the USB-serial adapter) and the robot's power (its battery, the main switch)";
  return "nothing arrived from the robot: check that it is switched on, the cable and its "
         "connectors (a loose plug, the USB-serial adapter), that the cable is on the robot's "
         "host serial port, and the baud rate";
}

Expected<void> P2osRobot::RequestConfig() {
  if (state_ != State::kConnected)
    return MakeError(ErrorCode::kProtocol, "not connected to the robot");
  return Send(p2os::EncodeCommand(Command::kConfig, 1));
}

Expected<void> P2osRobot::HandlePacket(const std::vector<std::uint8_t>& payload) {
  if (state_ == State::kConnected && p2os::IsConfigPacket(payload)) {
    auto config = p2os::DecodeConfigPacket(payload);
    if (config) {
      config_ = std::move(*config);
    } else {
      spdlog::warn("p2os: dropping config packet: {}", config.error().message);
    }
    return {};
  }
  if (state_ == State::kConnected && p2os::IsGyroPacket(payload)) {
    HandleGyro(payload);
    return {};
  }
  if (p2os::IsSip(payload)) {
    if (state_ == State::kConnected) return HandleSip(payload);
    if (state_ == State::kSync0 && lost_since_) {
      // SIPs still arrive but the robot does not hear the driver: lost until a write goes out.
      if (writes_failing_) return {};
      // The robot kept this driver's session open through the outage (a loose connector, not a
      // power cycle): take it up again, its counters went on counting.
      spdlog::info("p2os: the robot kept the session open; resuming it");
      state_ = State::kConnected;
      state_since_ = clock_.Now();
      return HandleSip(payload);
    }
    if (state_ == State::kSync0) {
      // The robot is still open from an earlier session: close it, then synchronise again.
      ++stats_.closes_of_stale_session;
      state_ = State::kClosingStale;
      state_since_ = clock_.Now();
      return Send(p2os::EncodeCommand(Command::kClose));
    }
    return {};
  }
  const std::uint8_t type = payload[0];
  switch (state_) {
    case State::kSync0:
      if (payload.size() == 1 && type == 0) {
        state_ = State::kSync1;
        last_sync_sent_ = clock_.Now();
        return Send(p2os::EncodeCommand(Command::kSync1));
      }
      break;
    case State::kSync1:
      if (payload.size() == 1 && type == 1) {
        state_ = State::kSync2;
        last_sync_sent_ = clock_.Now();
        return Send(p2os::EncodeCommand(Command::kSync2));
      }
      break;
    case State::kSync2:
      if (type == 2 && payload.size() > 1) return FinishHandshake(payload);
      break;
    default:
      break;
  }
  return {};
}

Expected<void> P2osRobot::FinishHandshake(const std::vector<std::uint8_t>& payload) {
  auto identity = p2os::DecodeSync2Reply(payload);
  if (!identity) return tl::unexpected(identity.error());
  identity_ = *identity;
  if (options_.profile.empty()) {
    auto profile = p2os::ProfileFor(identity_.subclass);
    if (!profile) {
      return MakeError(ErrorCode::kUnsupported,
                       "robot announces profile '{}', which floornav does not know; set "
                       "robot.profile to p3dx or p3dx-sh if it matches one",
                       identity_.subclass);
    }
    SetProfile(*profile);
  }
  state_ = State::kConnected;
  state_since_ = last_sip_ = clock_.Now();
  ++stats_.connections;
  for (const auto& packet :
       {p2os::EncodeCommand(Command::kOpen), p2os::EncodeCommand(Command::kPulse),
        p2os::EncodeCommand(Command::kEnable, 1),
        p2os::EncodeCommand(Command::kSonar, options_.enable_sonar ? 1 : 0)}) {
    if (auto ok = Send(packet); !ok) return ok;
  }
  if (options_.enable_gyro) return Send(p2os::EncodeCommand(Command::kGyro, 1));
  return {};
}

void P2osRobot::HandleGyro(const std::vector<std::uint8_t>& payload) {
  auto readings = p2os::DecodeGyroPacket(payload);
  if (!readings) {
    spdlog::debug("p2os: dropping gyro packet: {}", readings.error().message);
    return;
  }
  // Each reading is the rate over one 25 ms sample: integrate them in order.
  for (const auto& reading : *readings) {
    gyro_rate_radps_ = p2os::GyroRateRadps(reading, profile_.gyro_scaler);
    gyro_yaw_rad_ = gyro_yaw_rad_.value_or(0.0) + gyro_rate_radps_ * p2os::kGyroSamplePeriodS;
  }
  stats_.gyro_readings += static_cast<long long>(readings->size());
}

Expected<void> P2osRobot::HandleSip(const std::vector<std::uint8_t>& payload) {
  auto sip = p2os::DecodeSip(payload);
  if (!sip) {
    spdlog::debug("p2os: dropping SIP: {}", sip.error().message);
    return {};
  }
  ++stats_.sips;
  ++sips_this_connection_;
  last_sip_ = clock_.Now();
  lost_since_.reset();
  stats_.sonar_readings += static_cast<long long>(sip->sonar.size());
  UpdateOdometry(*sip);
  last_sip_decoded_ = *sip;
  linear_mps_ = 0.5 * (sip->left_vel + sip->right_vel) * profile_.vel_conv_mps_per_unit;
  angular_radps_ =
      (sip->right_vel - sip->left_vel) * profile_.vel_conv_mps_per_unit / profile_.wheel_base_m;
  for (const auto& reading : sip->sonar) {
    if (reading.index < 0 || reading.index >= static_cast<int>(ranges_m_.size())) continue;
    ranges_m_[reading.index] =
        std::min(options_.sonar_max_range_m, reading.range_raw * profile_.range_conv_m_per_unit);
  }
  return {};
}

namespace {
// How far apart two poses are, a radian counting as 0.3 m (the turn a robot makes in the time
// it drives that far).
double PoseGap(const Pose2& a, const Pose2& b) {
  return Distance(a.translation(), b.translation()) +
         0.3 * std::abs(AngleDifference(a.yaw_rad, b.yaw_rad));
}
}  // namespace

void P2osRobot::UpdateOdometry(const p2os::Sip& sip) {
  if (!reconnecting_) {
    T_connection_base_ = unwrapper_.Update(sip);
    return;
  }
  reconnecting_ = false;
  // The first SIP after a reconnect: counters restarted from zero (power cycle, or firmware
  // that resets them on OPEN) or kept. Whichever explains the reading with the smaller jump
  // wins; the robot barely moves while the link is down (its watchdog stops it).
  p2os::OdometryUnwrapper restarted(profile_);
  const Pose2 from_zero = restarted.Update(sip);
  p2os::OdometryUnwrapper continued = unwrapper_;
  const Pose2 kept = continued.Update(sip);
  if (PoseGap(from_zero, Pose2{}) < PoseGap(kept, T_connection_base_)) {
    T_odom_connection_ = T_odom_connection_ * T_connection_base_;
    unwrapper_ = restarted;
    T_connection_base_ = from_zero;
    ++stats_.odometry_rebases;
    spdlog::info("p2os: the robot restarted its odometry on reconnect; rebased");
    return;
  }
  unwrapper_ = continued;
  T_connection_base_ = kept;
}

Expected<void> P2osRobot::Connect(Duration timeout, const std::function<void()>& between) {
  const Timestamp start = clock_.Now();
  if (state_ != State::kConnected) {
    if (auto ok = StartSync(); !ok) return ok;
  }
  while (!connected()) {
    if (auto ok = Service(); !ok) return ok;
    if (connected()) break;
    if (clock_.Now() - start > timeout) {
      return MakeError(ErrorCode::kTimeout, "no P2OS robot answered within {:.1f} s: {}",
                       ToSeconds(timeout), DiagnoseSilence());
    }
    if (between) between();
  }
  return {};
}

Expected<void> P2osRobot::SetVelocity(double linear_mps, double angular_radps) {
  if (!std::isfinite(linear_mps) || !std::isfinite(angular_radps)) {
    return MakeError(ErrorCode::kInvalidArgument, "velocity command is not finite");
  }
  if (!connected()) {
    if (lost_since_)
      return MakeError(ErrorCode::kProtocol,
                       "the link to the robot is lost: no motion until it answers again");
    return MakeError(ErrorCode::kProtocol, "not connected to the robot");
  }
  const double v = std::clamp(linear_mps, -options_.max_linear_mps, options_.max_linear_mps);
  const double w =
      std::clamp(angular_radps, -options_.max_angular_radps, options_.max_angular_radps);
  if (auto ok = Send(p2os::EncodeCommand(Command::kVel, static_cast<int>(std::lround(v * 1000))));
      !ok)
    return ok;
  // The write found the link lost: the command is lost as on a dead wire, the driver holds.
  if (!connected()) return {};
  return Send(p2os::EncodeCommand(Command::kRvel, static_cast<int>(std::lround(RadToDeg(w)))));
}

Expected<void> P2osRobot::Stop() {
  // While a lost link resynchronises the robot may still be open and listening: a STOP costs
  // nothing, and a robot in its sync state ignores it.
  if (state_ != State::kConnected && !lost_since_) return {};
  return Send(p2os::EncodeCommand(Command::kStop));
}

Expected<Odometry> P2osRobot::ReadOdometry() {
  if (auto ok = Service(); !ok) return tl::unexpected(ok.error());
  if (!connected()) {
    if (lost_since_)
      return MakeError(ErrorCode::kTimeout, "no odometry: the link to the robot is lost");
    return MakeError(ErrorCode::kTimeout, "no odometry from the robot yet");
  }
  Odometry odometry;
  odometry.stamp = last_sip_;
  odometry.T_odom_base = T_odom_connection_ * T_connection_base_;
  odometry.linear_mps = linear_mps_;
  odometry.angular_radps = angular_radps_;
  if (gyro_yaw_rad_) {
    odometry.gyro_yaw_rad = gyro_yaw_rad_;
    odometry.gyro_yaw_rate_radps = gyro_rate_radps_;
  }
  return odometry;
}

Expected<SonarScan> P2osRobot::ReadSonar() {
  if (auto ok = Service(); !ok) return tl::unexpected(ok.error());
  if (!connected()) return MakeError(ErrorCode::kTimeout, "no sonar from the robot yet");
  SonarScan scan;
  scan.stamp = last_sip_;
  scan.ranges_m = ranges_m_;
  scan.max_range_m = options_.sonar_max_range_m;
  return scan;
}

}  // namespace floornav::robot
