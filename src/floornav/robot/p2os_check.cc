#include "floornav/robot/p2os_check.h"

#include <fmt/format.h>

#include <cmath>

namespace floornav::robot {

namespace {

// Services the driver until `done` says so or `seconds` pass; a lost link is an error.
Expected<void> ServiceUntil(P2osRobot& robot, const Clock& clock, double seconds,
                            const std::function<void()>& between,
                            const std::function<bool()>& done) {
  const Timestamp start = clock.Now();
  while (ToSeconds(clock.Now() - start) < seconds) {
    if (auto ok = robot.Service(); !ok) return ok;
    if (robot.LostSince())
      return MakeError(ErrorCode::kTimeout, "the robot stopped answering: {}",
                       robot.DiagnoseSilence());
    if (done && done()) return {};
    if (between) between();
  }
  return {};
}

void CheckConfig(const P2osCheckOptions& options, P2osCheckReport& r) {
  if (!r.config) {
    r.warnings.push_back(
        "the robot sent no configuration packet (firmware without CONFIG?): its watchdog "
        "cannot be read; test it by hand (docs/real-robot.md)");
    return;
  }
  const p2os::RobotConfig& c = *r.config;
  if (c.watchdog_ms == 0)
    r.problems.push_back(
        "the robot's watchdog is disabled (Watchdog 0 in its configuration): if floornav is "
        "killed the robot keeps driving; set Watchdog to 2000 ms with the robot's "
        "configuration tool");
  const int host_baud = p2os::HostBaudRate(c.host_baud);
  if (host_baud != 0 && host_baud != options.baud)
    r.warnings.push_back(
        fmt::format("the robot's configuration says HostBaud {} but it answered at {} baud",
                    host_baud, options.baud));
  if (c.low_battery_decivolts > 0 && r.battery_v > 0 && r.battery_v * 10 < c.low_battery_decivolts)
    r.problems.push_back(fmt::format("battery low: {:.1f} V, below the robot's alarm at {:.1f} V",
                                     r.battery_v, c.low_battery_decivolts / 10.0));
}

void CheckLink(const P2osCheckOptions& options, P2osCheckReport& r) {
  if (r.sip_rate_hz < options.min_sip_rate_hz)
    r.problems.push_back(
        fmt::format("only {:.1f} SIPs a second arrive (a Pioneer sends 10): the link drops packets",
                    r.sip_rate_hz));
  if (r.link_load > options.busy_link_load)
    r.warnings.push_back(fmt::format(
        "the link is {:.0f}% full at {} baud: one late byte delays a SIP; set the robot's "
        "HostBaud to 38400 and pass --baud 38400",
        100.0 * r.link_load, options.baud));
}

// Drives `distance_m` at `speed_mps` (negative: backwards) by odometry, then stops and lets
// the robot settle. Returns the odometry speed measured while cruising.
Expected<double> DriveStraight(P2osRobot& robot, const Clock& clock, double distance_m,
                               double speed_mps, const std::function<void()>& between) {
  auto start = robot.ReadOdometry();
  if (!start) return tl::unexpected(start.error());
  const Pose2 from = start->T_odom_base;
  double cruise_sum = 0.0;
  int cruise_n = 0;
  if (auto ok = robot.SetVelocity(speed_mps, 0.0); !ok) return tl::unexpected(ok.error());
  const double limit_s = 2.0 * distance_m / std::abs(speed_mps) + 2.0;
  auto done = [&] {
    auto odometry = robot.ReadOdometry();
    if (!odometry) return false;
    const double gone = Distance(odometry->T_odom_base.translation(), from.translation());
    if (gone > 0.25 * distance_m && gone < 0.9 * distance_m) {
      cruise_sum += std::abs(odometry->linear_mps);
      ++cruise_n;
    }
    return gone >= distance_m;
  };
  auto drove = ServiceUntil(robot, clock, limit_s, between, done);
  (void)robot.Stop();
  if (!drove) return tl::unexpected(drove.error());
  if (auto ok = ServiceUntil(robot, clock, 1.0, between, nullptr); !ok)
    return tl::unexpected(ok.error());
  return cruise_n > 0 ? cruise_sum / cruise_n : 0.0;
}

Expected<P2osDriveCheck> CheckDrive(P2osRobot& robot, const Clock& clock,
                                    const P2osCheckOptions& options,
                                    const std::function<void()>& between) {
  P2osDriveCheck d;
  d.commanded_m = options.drive_distance_m;
  d.commanded_mps = options.drive_speed_mps;
  auto start = robot.ReadOdometry();
  if (!start) return tl::unexpected(start.error());
  const Point2 origin = start->T_odom_base.translation();
  auto forward = DriveStraight(robot, clock, d.commanded_m, d.commanded_mps, between);
  if (!forward) return tl::unexpected(forward.error());
  d.measured_mps = *forward;
  auto there = robot.ReadOdometry();
  if (!there) return tl::unexpected(there.error());
  d.forward_m = Distance(there->T_odom_base.translation(), origin);
  auto back = DriveStraight(robot, clock, d.forward_m, -d.commanded_mps, between);
  if (!back) return tl::unexpected(back.error());
  auto end = robot.ReadOdometry();
  if (!end) return tl::unexpected(end.error());
  d.back_to_start_m = Distance(end->T_odom_base.translation(), origin);
  d.speed_error = std::abs(d.measured_mps - d.commanded_mps) / d.commanded_mps;
  return d;
}

}  // namespace

Expected<P2osCheckReport> RunP2osCheck(
    P2osRobot& robot, const Clock& clock, const P2osCheckOptions& options,
    const std::function<void()>& between,
    const std::function<void(const P2osCheckSample&)>& on_sample) {
  P2osCheckReport r;
  r.baud = options.baud;
  r.identity = robot.identity();
  if (auto ok = robot.RequestConfig(); !ok) return tl::unexpected(ok.error());
  if (auto ok = ServiceUntil(robot, clock, options.config_wait_s, between,
                             [&] { return robot.config().has_value(); });
      !ok)
    return tl::unexpected(ok.error());
  r.config = robot.config();

  // Live readings: the rates are measured over them.
  const P2osStats before = robot.stats();
  const Timestamp t0 = clock.Now();
  Timestamp next_sample = t0;
  auto sample = [&] {
    const Timestamp now = clock.Now();
    if (now < next_sample) return false;
    next_sample = now + FromSeconds(options.sample_period_s);
    auto odometry = robot.ReadOdometry();
    auto sonar = robot.ReadSonar();
    if (!odometry || !sonar) return false;
    r.samples.push_back({ToSeconds(now - t0), *odometry, sonar->ranges_m});
    if (on_sample) on_sample(r.samples.back());
    return false;
  };
  if (auto ok = ServiceUntil(robot, clock, options.seconds, between, sample); !ok)
    return tl::unexpected(ok.error());
  r.measured_s = ToSeconds(clock.Now() - t0);
  const P2osStats& after = robot.stats();
  if (r.measured_s > 0) {
    r.sip_rate_hz = (after.sips - before.sips) / r.measured_s;
    r.bytes_per_s =
        static_cast<double>(after.bytes_received - before.bytes_received) / r.measured_s;
    if (options.baud > 0) r.link_load = 10.0 * r.bytes_per_s / options.baud;
  }
  if (robot.last_sip()) r.battery_v = robot.last_sip()->battery_decivolts / 10.0;
  CheckConfig(options, r);
  CheckLink(options, r);

  if (options.drive) {
    auto drive = CheckDrive(robot, clock, options, between);
    if (!drive) return tl::unexpected(drive.error());
    r.drive = *drive;
    if (drive->speed_error > options.max_drive_error)
      r.problems.push_back(
          fmt::format("driving at {:.2f} m/s the odometry measured {:.2f} m/s: the robot profile's "
                      "conversion factors do not fit this robot (robot.profile: p3dx or p3dx-sh?)",
                      drive->commanded_mps, drive->measured_mps));
    if (drive->forward_m < 0.5 * drive->commanded_m)
      r.problems.push_back(fmt::format(
          "commanded {:.2f} m forward, the odometry counted {:.2f} m: are the motors enabled "
          "(the motor button) and the wheels free?",
          drive->commanded_m, drive->forward_m));
  }
  return r;
}

}  // namespace floornav::robot
