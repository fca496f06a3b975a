// `floornav robot check` end to end: the executable talks through a pseudo-terminal, as to a
// serial port, to the P2OS emulator run here in real time in front of an exact differential
// drive.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include "floornav/app/testing_cli.h"
#include "floornav/robot/byte_link.h"
#include "floornav/robot/testing/exact_base.h"
#include "floornav/sim/p2os_emulator.h"

namespace floornav::app {
namespace {

using ::testing::HasSubstr;
using testing::RunFloornav;

// The robot: an exact differential drive whose 16 sonars see 0.5 m to 4.25 m.
std::vector<double> SonarRanges() {
  std::vector<double> ranges;
  for (int i = 0; i < 16; ++i) ranges.push_back(0.5 + 0.25 * i);
  return ranges;
}

// The emulated robot on a pseudo-terminal's master end, serviced in real time by a thread.
class EmulatedRobot {
 public:
  explicit EmulatedRobot(sim::P2osEmulatorOptions options = {}) {
    auto pty = robot::OpenPseudoTerminal();
    EXPECT_TRUE(pty) << pty.error().message;
    pty_ = std::move(*pty);
    emulator_ = std::make_unique<sim::P2osEmulator>(base_, options);
    thread_ = std::thread([this] { Run(); });
  }
  ~EmulatedRobot() {
    stop_ = true;
    thread_.join();
  }
  std::string robot_flag() const { return "p2os:" + pty_.slave_path; }

 private:
  void Run() {
    SteadyClock clock;
    Timestamp last = clock.Now();
    while (!stop_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      const Timestamp now = clock.Now();
      base_.Step(ToSeconds(now - last));
      last = now;
      // Errors are the slave end not (or no longer) open: the robot waits.
      (void)emulator_->Service(now, *pty_.master);
    }
  }

  robot::testing::ExactBase base_{SonarRanges()};
  robot::PseudoTerminal pty_;
  std::unique_ptr<sim::P2osEmulator> emulator_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST(RobotCheckCliTest, PrintsTheRobotItsLinkAndItsSensorsAndDrives) {
  EmulatedRobot robot;
  auto r = RunFloornav(FLOORNAV_EXE,
                       "robot check --robot " + robot.robot_flag() + " --seconds 1.5 --drive");
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("name       floornav-sim"));
  EXPECT_THAT(r.out, HasSubstr("type       Pioneer / p3dx"));
  EXPECT_THAT(r.out, HasSubstr("firmware   floornav-emulator 1.0"));
  EXPECT_THAT(r.out, HasSubstr("watchdog   enabled: the robot stops 2.0 s after"));
  EXPECT_THAT(r.out, HasSubstr("battery    13.0 V"));
  EXPECT_THAT(r.out, HasSubstr("link load"));
  EXPECT_THAT(r.out, HasSubstr("sonar m 0.50 0.75 1.00"));
  EXPECT_THAT(r.out, HasSubstr("drive: commanded 0.20 m forward and back at 0.10 m/s"));
  EXPECT_THAT(r.out, HasSubstr("result: ready"));
  // 16 sonar readings a SIP, 10 SIPs a second: most of a 9600-baud link.
  EXPECT_THAT(r.out, HasSubstr("warning: the link is"));
}

TEST(RobotCheckCliTest, ADisabledWatchdogFailsTheCheckWithExitCodeThree) {
  sim::P2osEmulatorOptions options;
  auto config = sim::DefaultEmulatorConfig(options);
  config.watchdog_ms = 0;
  config.firmware_version.reset();  // older firmware
  options.config = config;
  EmulatedRobot robot(options);
  auto r = RunFloornav(FLOORNAV_EXE,
                       "robot check --robot " + robot.robot_flag() + " --seconds 0.5 --baud 38400");
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("watchdog   DISABLED"));
  EXPECT_THAT(r.out, HasSubstr("problem: the robot's watchdog is disabled"));
  EXPECT_THAT(r.out, HasSubstr("firmware   (not reported)"));
  EXPECT_THAT(r.out, ::testing::Not(HasSubstr("warning: the link is")));
}

TEST(RobotCheckCliTest, JsonForScripts) {
  EmulatedRobot robot;
  auto r = RunFloornav(FLOORNAV_EXE,
                       "--json robot check --robot " + robot.robot_flag() + " --seconds 0.5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["name"], "floornav-sim");
  EXPECT_EQ(j["watchdog_ms"], 2000);
  EXPECT_EQ(j["sonar_m"].size(), 16u);
  EXPECT_GT(j["sip_rate_hz"].get<double>(), 7.0);
}

TEST(RobotCheckCliTest, NobodyAnsweringIsExitOneWithWhatToCheck) {
  auto pty = robot::OpenPseudoTerminal();
  ASSERT_TRUE(pty);
  auto r = RunFloornav(FLOORNAV_EXE,
                       "robot check --robot p2os:" + pty->slave_path + " --connect-timeout 1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("no P2OS robot answered"));
  EXPECT_THAT(r.err, HasSubstr("switched on"));
}

TEST(RobotCheckCliTest, AMissingDeviceAndAWrongRobotFlag) {
  auto missing = RunFloornav(FLOORNAV_EXE, "robot check --robot p2os:/dev/floornav-no-such-tty");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, HasSubstr("plugged in"));
  EXPECT_EQ(RunFloornav(FLOORNAV_EXE, "robot check --robot sim").exit_code, 2);
}

}  // namespace
}  // namespace floornav::app
