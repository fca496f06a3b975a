// `floornav robot check --robot p2os:DEVICE`: the first command to run on a real Pioneer
// (docs/real-robot.md). Exit codes: 0 the robot is ready (warnings may be printed), 1 it could
// not be reached or the link broke (the message says what to check), 2 usage, 3 the robot
// answered but a check failed (watchdog disabled, battery low, odometry off the command, ...).
#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/core/clock.h"
#include "floornav/core/json_text.h"
#include "floornav/robot/byte_link.h"
#include "floornav/robot/p2os_check.h"
#include "floornav/robot/p2os_robot.h"

namespace floornav::app {
namespace {

constexpr int kCheckFailedStatus = 3;

struct CheckArgs {
  std::string robot;
  robot::P2osCheckOptions check;
  double connect_timeout_s = 10.0;
};

void PrintLine(const std::string& line) { std::fputs((line + "\n").c_str(), stdout); }

std::string SampleLine(const robot::P2osCheckSample& s) {
  std::string line = fmt::format(
      "  {:5.1f} s  odometry x {:+.3f} m  y {:+.3f} m  {:+6.1f} deg  "
      "v {:+.2f} m/s  sonar m",
      s.time_s, s.odometry.T_odom_base.x, s.odometry.T_odom_base.y,
      RadToDeg(s.odometry.T_odom_base.yaw_rad), s.odometry.linear_mps);
  for (double r : s.sonar_m) line += fmt::format(" {:.2f}", r);
  return line;
}

void PrintIdentity(const robot::P2osCheckReport& r) {
  PrintLine(fmt::format("robot on {} at {} baud", r.device, r.baud));
  PrintLine(fmt::format("  name       {}", r.config ? r.config->name : r.identity.name));
  PrintLine(fmt::format("  type       {} / {}", r.identity.robot_class, r.identity.subclass));
  if (!r.config) {
    PrintLine("  firmware   (no configuration packet)");
    PrintLine("  watchdog   not reported by the firmware");
  } else {
    const auto& c = *r.config;
    PrintLine(fmt::format("  config     type {}, subtype {}, serial {}", c.type, c.subtype,
                          c.serial_number));
    PrintLine(fmt::format("  firmware   {}", c.firmware_version.value_or("(not reported)")));
    PrintLine(c.watchdog_ms > 0
                  ? fmt::format("  watchdog   enabled: the robot stops {:.1f} s after the last "
                                "command",
                                c.watchdog_ms / 1000.0)
                  : std::string("  watchdog   DISABLED"));
  }
  PrintLine(fmt::format("  battery    {:.1f} V", r.battery_v));
  PrintLine(
      fmt::format("  SIP rate   {:.1f} Hz, {:.0f} bytes/s from the robot: link load {:.0f}% "
                  "of {} baud",
                  r.sip_rate_hz, r.bytes_per_s, 100.0 * r.link_load, r.baud));
}

void PrintDriveAndVerdict(const robot::P2osCheckReport& r) {
  if (r.drive) {
    const auto& d = *r.drive;
    PrintLine(fmt::format("drive: commanded {:.2f} m forward and back at {:.2f} m/s", d.commanded_m,
                          d.commanded_mps));
    PrintLine(
        fmt::format("  odometry   {:.3f} m forward at {:.3f} m/s ({:.0f}% off the command), "
                    "back to {:.3f} m from the start",
                    d.forward_m, d.measured_mps, 100.0 * d.speed_error, d.back_to_start_m));
  }
  for (const auto& w : r.warnings) PrintLine("warning: " + w);
  for (const auto& p : r.problems) PrintLine("problem: " + p);
  PrintLine(r.problems.empty() ? "result: ready"
                               : fmt::format("result: {} problem(s)", r.problems.size()));
}

nlohmann::json ToJson(const robot::P2osCheckReport& r) {
  nlohmann::json j = {{"device", r.device},
                      {"baud", r.baud},
                      {"name", r.config ? r.config->name : r.identity.name},
                      {"type", r.identity.robot_class},
                      {"subtype", r.identity.subclass},
                      {"battery_v", r.battery_v},
                      {"sip_rate_hz", r.sip_rate_hz},
                      {"bytes_per_s", r.bytes_per_s},
                      {"link_load", r.link_load},
                      {"problems", r.problems},
                      {"warnings", r.warnings}};
  j["firmware"] = r.config && r.config->firmware_version
                      ? nlohmann::json(*r.config->firmware_version)
                      : nlohmann::json(nullptr);
  j["watchdog_ms"] = r.config ? nlohmann::json(r.config->watchdog_ms) : nlohmann::json(nullptr);
  if (!r.samples.empty()) j["sonar_m"] = r.samples.back().sonar_m;
  if (r.drive)
    j["drive"] = {{"commanded_m", r.drive->commanded_m},
                  {"commanded_mps", r.drive->commanded_mps},
                  {"forward_m", r.drive->forward_m},
                  {"measured_mps", r.drive->measured_mps},
                  {"back_to_start_m", r.drive->back_to_start_m}};
  return j;
}

Expected<void> RunCheck(const CheckArgs& a, const GlobalOptions& globals) {
  if (!a.robot.starts_with("p2os:") || a.robot.size() <= 5)
    return MakeError(ErrorCode::kUsage, "--robot {}: expected p2os:DEVICE (e.g. p2os:/dev/ttyUSB0)",
                     a.robot);
  const std::string device = a.robot.substr(5);
  auto config = LoadFloornavConfig(globals);  // the p2os section: the driver's options
  if (!config) return tl::unexpected(config.error());
  SteadyClock clock;
  auto link = robot::OpenSerialPort(device, a.check.baud);
  if (!link) return tl::unexpected(link.error());
  robot::P2osRobot base(std::move(*link), clock, config->p2os);
  auto pause = [] { std::this_thread::sleep_for(std::chrono::milliseconds(5)); };
  if (auto ok = base.Connect(FromSeconds(a.connect_timeout_s), pause); !ok)
    return tl::unexpected(Annotate(
        ok.error(), fmt::format("connecting to the robot on {} at {} baud", device, a.check.baud)));
  if (!globals.json)
    PrintLine(fmt::format("connected to {} on {}; reading for {:.0f} s", base.identity().name,
                          device, a.check.seconds));
  auto on_sample = [&](const robot::P2osCheckSample& s) {
    if (!globals.json) PrintLine(SampleLine(s));
  };
  auto report = robot::RunP2osCheck(base, clock, a.check, pause, on_sample);
  (void)base.Stop();
  if (!report) return tl::unexpected(Annotate(report.error(), "robot check"));
  report->device = device;
  if (globals.json) {
    PrintLine(JsonText(ToJson(*report), 2));
  } else {
    PrintIdentity(*report);
    PrintDriveAndVerdict(*report);
  }
  if (!report->problems.empty()) SetExitStatus(kCheckFailedStatus);
  return {};
}

FLOORNAV_COMMAND(robot, "robot",
                 "A real robot: `robot check --robot p2os:DEVICE` tests the link, the sensors, the "
                 "watchdog and (with --drive) the motors") {
  auto args = std::make_shared<CheckArgs>();
  cmd.require_subcommand(1);
  CLI::App* check = cmd.add_subcommand(
      "check",
      "Connect, print the robot's identity, firmware, watchdog, battery, SIP rate and link load, "
      "odometry and sonar live; with --drive move 0.2 m forward and back. Exit 0 ready, 1 not "
      "reached, 2 usage, 3 a check failed");
  check->add_option("--robot", args->robot, "p2os:DEVICE (e.g. p2os:/dev/ttyUSB0)")->required();
  check->add_option("--baud", args->check.baud, "serial baud rate")->capture_default_str();
  check->add_option("--seconds", args->check.seconds, "live readings for this long")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  check->add_flag("--drive", args->check.drive,
                  "drive 0.2 m forward and back at 0.1 m/s and compare odometry with the command "
                  "(clear 0.5 m in front of the robot)");
  check->add_option("--connect-timeout", args->connect_timeout_s, "seconds to wait for the robot")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  return
      [args](const GlobalOptions& globals) -> Expected<void> { return RunCheck(*args, globals); };
}

}  // namespace
}  // namespace floornav::app
