// The real P2OS driver (robot/p2os_robot.h) against the emulator, with the faults a serial link
// to a Pioneer shows: bad checksums, garbage, split reads, a stale open session, counter wrap,
// a silent link, and the robot's watchdog.
#include "floornav/sim/p2os_emulator.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <thread>

#include "floornav/robot/p2os_robot.h"
#include "floornav/robot/testing/exact_base.h"
#include "floornav/robot/testing/memory_link.h"
#include "floornav/sim/p2os_sim_robot.h"

namespace floornav::sim {
namespace {

// The fake robot: an exact differential drive whose sonar 3 sees an obstacle at 0.42 m.
robot::testing::ExactBase FakeBase() {
  std::vector<double> ranges(16, 2.5);
  ranges[3] = 0.42;
  return robot::testing::ExactBase(ranges);
}

// Driver + emulator over a pair of links (a socket pair unless one is given), stepped on one
// manual clock.
struct Rig {
  using LinkPair = std::pair<std::unique_ptr<robot::ByteLink>, std::unique_ptr<robot::ByteLink>>;
  explicit Rig(P2osEmulatorOptions emulator_options = {}, robot::P2osOptions driver_options = {})
      : Rig(SocketPair(), emulator_options, driver_options) {}
  Rig(LinkPair links, P2osEmulatorOptions emulator_options, robot::P2osOptions driver_options) {
    robot_end = std::move(links.second);
    emulator = std::make_unique<P2osEmulator>(base, emulator_options);
    driver = std::make_unique<robot::P2osRobot>(std::move(links.first), clock, driver_options);
  }
  static LinkPair SocketPair() {
    auto pair = robot::MakeLinkPair();
    EXPECT_TRUE(pair);
    if (!pair) return {};
    return {std::move(pair->first), std::move(pair->second)};
  }
  void Tick(double dt = 0.01) {
    clock.Advance(FromSeconds(dt));
    base.Step(dt);
    ASSERT_TRUE(emulator->Service(clock.Now(), *robot_end));
  }
  Expected<void> Connect() {
    return driver->Connect(FromSeconds(10), [this] { Tick(); });
  }
  // Runs `seconds` of time, servicing the driver every tick.
  void Run(double seconds) {
    for (double t = 0; t < seconds; t += 0.01) {
      Tick();
      ASSERT_TRUE(driver->Service());
    }
  }

  ManualClock clock;
  robot::testing::ExactBase base = FakeBase();
  std::unique_ptr<robot::ByteLink> robot_end;
  std::unique_ptr<P2osEmulator> emulator;
  std::unique_ptr<robot::P2osRobot> driver;
};

TEST(P2osDriverTest, HandshakeThenVelocityMovesTheRobotAndOdometryFollows) {
  Rig rig;
  ASSERT_TRUE(rig.Connect());
  EXPECT_EQ(rig.driver->identity().subclass, "p3dx");
  ASSERT_TRUE(rig.driver->SetVelocity(0.2, 0.0));
  rig.Run(2.0);
  auto odometry = rig.driver->ReadOdometry();
  ASSERT_TRUE(odometry) << odometry.error().message;
  EXPECT_NEAR(odometry->T_odom_base.x, rig.base.pose().x, 0.03);  // one SIP period behind at most
  EXPECT_NEAR(odometry->T_odom_base.x, 0.4, 0.04);
  EXPECT_NEAR(odometry->linear_mps, 0.2, 0.01);
  auto sonar = rig.driver->ReadSonar();
  ASSERT_TRUE(sonar);
  ASSERT_EQ(sonar->ranges_m.size(), 16u);
  EXPECT_NEAR(sonar->ranges_m[3], 0.42, 0.001);
}

TEST(P2osDriverTest, TurnCommandsAreInDegreesPerSecondOnTheWire) {
  Rig rig;
  ASSERT_TRUE(rig.Connect());
  ASSERT_TRUE(rig.driver->SetVelocity(0.0, DegToRad(30)));
  rig.Run(1.0);
  auto odometry = rig.driver->ReadOdometry();
  ASSERT_TRUE(odometry);
  EXPECT_NEAR(RadToDeg(odometry->T_odom_base.yaw_rad), 30.0, 3.5);
}

TEST(P2osDriverTest, SurvivesBadChecksumsGarbageAndSplitReads) {
  P2osEmulatorOptions faults;
  faults.corrupt_every_nth_packet = 4;
  faults.garbage_bytes_per_packet = 5;
  faults.max_bytes_per_service = 12;  // ~1200 bytes/s: a 9600-baud link carries 960
  Rig rig(faults);
  ASSERT_TRUE(rig.Connect());
  ASSERT_TRUE(rig.driver->SetVelocity(0.3, 0.0));
  rig.Run(2.0);
  auto odometry = rig.driver->ReadOdometry();
  ASSERT_TRUE(odometry);
  EXPECT_NEAR(odometry->T_odom_base.x, rig.base.pose().x, 0.06);
  EXPECT_GT(rig.driver->stats().bad_checksums, 0);
  EXPECT_GT(rig.driver->stats().skipped_bytes, 0);
}

TEST(P2osDriverTest, ClosesARobotStillOpenFromAnEarlierSession) {
  P2osEmulatorOptions faults;
  faults.start_open = true;
  Rig rig(faults);
  ASSERT_TRUE(rig.Connect());
  EXPECT_EQ(rig.driver->stats().closes_of_stale_session, 1);
  EXPECT_TRUE(rig.emulator->is_open());
}

TEST(P2osDriverTest, OdometryUnwrapsPositionCountersOverLongDrives) {
  Rig rig;  // p3dx: 0.485 mm per unit, the 15-bit counter wraps every 15.9 m
  ASSERT_TRUE(rig.Connect());
  ASSERT_TRUE(rig.driver->SetVelocity(0.75, 0.0));
  rig.Run(54.0);  // about 40 m
  auto odometry = rig.driver->ReadOdometry();
  ASSERT_TRUE(odometry);
  EXPECT_GT(rig.base.pose().x, 39.0);
  EXPECT_NEAR(odometry->T_odom_base.x, rig.base.pose().x, 0.1);
}

TEST(P2osDriverTest, KeepAliveHoldsTheWatchdogOff) {
  Rig rig;
  ASSERT_TRUE(rig.Connect());
  ASSERT_TRUE(rig.driver->SetVelocity(0.1, 0.0));
  rig.Run(5.0);  // no new commands, only Service(): PULSEs must keep the robot going
  EXPECT_NEAR(rig.base.v(), 0.1, 1e-9);
  EXPECT_EQ(rig.emulator->stats().watchdog_stops, 0);
}

TEST(P2osDriverTest, RobotWatchdogStopsMotorsWhenTheDriverFallsSilent) {
  Rig rig;
  ASSERT_TRUE(rig.Connect());
  ASSERT_TRUE(rig.driver->SetVelocity(0.1, 0.0));
  for (int i = 0; i < 300; ++i) rig.Tick();  // 3 s without servicing the driver
  EXPECT_EQ(rig.base.v(), 0.0);
  EXPECT_EQ(rig.emulator->stats().watchdog_stops, 1);
}

TEST(P2osDriverTest, ReconnectsAfterASilentLinkWithContinuousOdometry) {
  P2osEmulatorOptions faults;
  faults.silent_from_s = 3.0;
  faults.silent_for_s = 2.0;
  faults.reset_after_silence = true;  // the robot came back as if power-cycled
  Rig rig(faults);
  ASSERT_TRUE(rig.Connect());
  ASSERT_TRUE(rig.driver->SetVelocity(0.2, 0.0));
  rig.Run(2.5);
  const double before = rig.driver->ReadOdometry()->T_odom_base.x;
  rig.Run(4.0);  // through the silence and the reconnect
  EXPECT_EQ(rig.driver->stats().connections, 2);
  EXPECT_TRUE(rig.driver->connected());
  ASSERT_TRUE(rig.driver->SetVelocity(0.2, 0.0));
  rig.Run(1.0);
  auto after = rig.driver->ReadOdometry();
  ASSERT_TRUE(after);
  // The robot restarted its counters; the driver's odometry must not jump back to zero.
  EXPECT_GT(after->T_odom_base.x, before);
}

// Drives 1 s at 0.2 m/s, stops, lets the link drop for 3 s and come back; returns the
// driver's odometry x before the drop (the robot is at rest through the outage).
double DriveThenDropTheLink(Rig& rig) {
  EXPECT_TRUE(rig.Connect());
  EXPECT_TRUE(rig.driver->SetVelocity(0.2, 0.0));
  rig.Run(1.0);
  EXPECT_TRUE(rig.driver->SetVelocity(0.0, 0.0));
  rig.Run(0.5);
  const double before = rig.driver->ReadOdometry()->T_odom_base.x;
  rig.emulator->DropLink(rig.clock.Now(), 3.0);
  rig.Run(2.0);
  EXPECT_TRUE(rig.driver->LostSince().has_value());
  EXPECT_FALSE(rig.driver->ReadOdometry());
  rig.Run(3.0);
  EXPECT_TRUE(rig.driver->connected());
  EXPECT_FALSE(rig.driver->LostSince().has_value());
  return before;
}

TEST(P2osDriverTest, ARobotThatKeptTheSessionOpenIsTakenUpWithItsCounters) {
  Rig rig;  // the robot stays open through the outage (a loose connector)
  const double before = DriveThenDropTheLink(rig);
  EXPECT_EQ(rig.driver->stats().connections, 1);
  EXPECT_EQ(rig.driver->stats().resyncs, 1);
  EXPECT_EQ(rig.driver->stats().closes_of_stale_session, 0);
  EXPECT_EQ(rig.driver->stats().odometry_rebases, 0);
  EXPECT_NEAR(rig.driver->ReadOdometry()->T_odom_base.x, before, 1e-3);
  ASSERT_TRUE(rig.driver->SetVelocity(0.2, 0.0));
  rig.Run(1.0);
  EXPECT_NEAR(rig.driver->ReadOdometry()->T_odom_base.x, rig.base.pose().x, 0.03);
}

TEST(P2osDriverTest, OdometryIsRebasedWhenTheRobotRestartsItsCountersOnReconnect) {
  P2osEmulatorOptions robot;
  robot.reset_after_silence = true;  // power-cycled: a new handshake and OPEN
  robot.reset_odometry_on_open = true;
  Rig rig(robot);
  const double before = DriveThenDropTheLink(rig);
  EXPECT_NEAR(before, 0.2, 0.03);
  EXPECT_EQ(rig.driver->stats().odometry_rebases, 1);
  EXPECT_EQ(rig.driver->stats().resyncs, 1);
  EXPECT_EQ(rig.driver->stats().connections, 2);
  EXPECT_NEAR(rig.driver->ReadOdometry()->T_odom_base.x, before, 1e-3);
  ASSERT_TRUE(rig.driver->SetVelocity(0.2, 0.0));
  rig.Run(1.0);
  EXPECT_NEAR(rig.driver->ReadOdometry()->T_odom_base.x, rig.base.pose().x, 0.03);
}

TEST(P2osDriverTest, OdometryContinuesWhenTheRobotKeepsItsCountersOnReconnect) {
  P2osEmulatorOptions robot;
  robot.reset_after_silence = true;
  robot.reset_odometry_on_open = false;
  Rig rig(robot);
  const double before = DriveThenDropTheLink(rig);
  EXPECT_EQ(rig.driver->stats().odometry_rebases, 0);
  EXPECT_NEAR(rig.driver->ReadOdometry()->T_odom_base.x, before, 1e-3);
  ASSERT_TRUE(rig.driver->SetVelocity(0.2, 0.0));
  rig.Run(1.0);
  EXPECT_NEAR(rig.driver->ReadOdometry()->T_odom_base.x, rig.base.pose().x, 0.03);
}

TEST(P2osDriverTest, RobotWatchdogActsWhileTheLinkIsDown) {
  Rig rig;
  ASSERT_TRUE(rig.Connect());
  ASSERT_TRUE(rig.driver->SetVelocity(0.2, 0.0));
  rig.Run(0.5);
  ASSERT_EQ(rig.base.v(), 0.2);
  rig.emulator->DropLink(rig.clock.Now(), 5.0);
  rig.Run(3.0);
  EXPECT_EQ(rig.base.v(), 0.0);
  EXPECT_EQ(rig.emulator->stats().watchdog_stops, 1);
}

TEST(P2osDriverTest, GyroPacketsFillTheOdometrysGyroFields) {
  P2osEmulatorOptions robot;
  robot.has_gyro = true;
  robot::P2osOptions driver;
  driver.enable_gyro = true;
  Rig rig(robot, driver);
  ASSERT_TRUE(rig.Connect());
  ASSERT_TRUE(rig.driver->SetVelocity(0.1, 0.5));
  rig.Run(4.0);
  auto odometry = rig.driver->ReadOdometry();
  ASSERT_TRUE(odometry);
  ASSERT_TRUE(odometry->gyro_yaw_rad.has_value());
  ASSERT_TRUE(odometry->gyro_yaw_rate_radps.has_value());
  // Readings are quantised to one ADC count (p2os_protocol.h), and the last SIP's readings lag
  // the base by up to one SIP period.
  EXPECT_NEAR(*odometry->gyro_yaw_rate_radps, 0.5, 0.01);
  EXPECT_NEAR(*odometry->gyro_yaw_rad, odometry->T_odom_base.yaw_rad, 0.03);
  EXPECT_NEAR(*odometry->gyro_yaw_rad, 2.0, 0.08);
  EXPECT_GE(rig.driver->stats().gyro_readings, 150);  // 40 a second
  EXPECT_EQ(DefaultEmulatorConfig(robot).gyro_type, 1);
}

TEST(P2osDriverTest, ARobotWithoutAGyroLeavesTheGyroFieldsEmpty) {
  robot::P2osOptions driver;
  driver.enable_gyro = true;
  Rig rig({}, driver);
  ASSERT_TRUE(rig.Connect());
  ASSERT_TRUE(rig.driver->SetVelocity(0.1, 0.5));
  rig.Run(1.0);
  auto odometry = rig.driver->ReadOdometry();
  ASSERT_TRUE(odometry);
  EXPECT_FALSE(odometry->gyro_yaw_rad.has_value());
  EXPECT_FALSE(odometry->gyro_yaw_rate_radps.has_value());
  EXPECT_EQ(rig.driver->stats().gyro_readings, 0);
}

TEST(P2osDriverTest, TheRobotAnswersConfigWithTheChosenPacket) {
  P2osEmulatorOptions robot;
  robot::p2os::RobotConfig config = DefaultEmulatorConfig(robot);
  config.name = "lab-pioneer";
  config.watchdog_ms = 0;
  config.firmware_version = "ARCOS 1.9";
  robot.config = config;
  Rig rig(robot);
  ASSERT_TRUE(rig.Connect());
  EXPECT_FALSE(rig.driver->config());
  ASSERT_TRUE(rig.driver->RequestConfig());
  rig.Run(0.2);
  ASSERT_TRUE(rig.driver->config());
  EXPECT_EQ(rig.driver->config()->name, "lab-pioneer");
  EXPECT_EQ(rig.driver->config()->watchdog_ms, 0);
  EXPECT_EQ(rig.driver->config()->firmware_version, "ARCOS 1.9");
  // The watchdog it reports off is off: a silent driver leaves the robot driving.
  ASSERT_TRUE(rig.driver->SetVelocity(0.1, 0.0));
  for (int i = 0; i < 300; ++i) rig.Tick();
  EXPECT_EQ(rig.base.v(), 0.1);
}

TEST(P2osDriverTest, AChecksumStormOnALiveLinkIsCounted) {
  Rig rig;
  ASSERT_TRUE(rig.Connect());
  rig.emulator->SetCorruption(2);
  rig.Run(3.0);
  EXPECT_TRUE(rig.driver->connected());  // half the SIPs still arrive
  EXPECT_GE(rig.driver->stats().checksum_storms, 2);
}

TEST(P2osDriverTest, SilenceIsExplainedByWhatArrived) {
  {
    P2osEmulatorOptions storm;
    storm.corrupt_every_nth_packet = 1;
    Rig rig(storm);
    auto result = rig.Connect();
    ASSERT_FALSE(result);
    EXPECT_NE(result.error().message.find("checksum storm"), std::string::npos)
        << result.error().message;
  }
  {
    auto pair = robot::MakeLinkPair();
    ASSERT_TRUE(pair);
    ManualClock clock;
    robot::P2osRobot driver(std::move(pair->first), clock);
    const std::uint8_t noise[] = {0x13, 0x99, 0x42, 0x07, 0x55, 0x81};
    auto result = driver.Connect(FromSeconds(1), [&] {
      clock.Advance(FromSeconds(0.05));
      ASSERT_TRUE(pair->second->Write(noise));
    });
    ASSERT_FALSE(result);
    EXPECT_NE(result.error().message.find("baud rate"), std::string::npos)
        << result.error().message;
  }
}

TEST(P2osDriverTest, CommandsBeforeTheConnectionAreRefusedClearly) {
  Rig rig;
  auto result = rig.driver->SetVelocity(0.1, 0);
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, ErrorCode::kProtocol);
  EXPECT_FALSE(rig.driver->ReadOdometry());
  EXPECT_FALSE(rig.driver->SetVelocity(std::nan(""), 0));
}

TEST(P2osDriverTest, NobodyAnsweringTimesOut) {
  auto pair = robot::MakeLinkPair();
  ASSERT_TRUE(pair);
  ManualClock clock;
  robot::P2osRobot driver(std::move(pair->first), clock);
  auto result = driver.Connect(FromSeconds(2), [&] { clock.Advance(FromSeconds(0.05)); });
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, ErrorCode::kTimeout);
  EXPECT_NE(result.error().message.find("switched on"), std::string::npos);
}

TEST(P2osDriverTest, ConnectsThroughAPseudoTerminalLikeASerialPort) {
  auto pty = robot::OpenPseudoTerminal();
  ASSERT_TRUE(pty) << pty.error().message;
  auto port = robot::OpenSerialPort(pty->slave_path, 9600);
  ASSERT_TRUE(port) << port.error().message;
  ManualClock clock;
  robot::testing::ExactBase base = FakeBase();
  P2osEmulator emulator(base, {});
  robot::P2osRobot driver(std::move(*port), clock);
  // A pseudo-terminal delivers bytes asynchronously: give it real time between services.
  auto result = driver.Connect(FromSeconds(10), [&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    clock.Advance(FromSeconds(0.01));
    ASSERT_TRUE(emulator.Service(clock.Now(), *pty->master));
  });
  ASSERT_TRUE(result) << result.error().message;
  EXPECT_EQ(driver.identity().name, "floornav-sim");
}

// Driver + emulator over in-memory links whose faults the test sets on the driver's end.
struct MemoryRig : Rig {
  MemoryRig() : MemoryRig(robot::testing::MakeMemoryLinkPair()) {}
  robot::testing::MemoryLink* driver_end = nullptr;

 private:
  using MemoryLinks = std::pair<std::unique_ptr<robot::testing::MemoryLink>,
                                std::unique_ptr<robot::testing::MemoryLink>>;
  explicit MemoryRig(MemoryLinks links) : MemoryRig(links.first.get(), std::move(links)) {}
  MemoryRig(robot::testing::MemoryLink* driver_link, MemoryLinks&& links)
      : Rig({std::move(links.first), std::move(links.second)}, {}, {}) {
    driver_end = driver_link;
  }
};

TEST(P2osDriverTest, TheWriteDeadlineIsSetOnTheLink) {
  MemoryRig rig;
  EXPECT_EQ(rig.driver_end->write_deadline(), FromSeconds(robot::P2osOptions{}.write_deadline_s));
}

TEST(P2osDriverTest, AWedgedAdapterIsALostLinkNotAnError) {
  MemoryRig rig;
  ASSERT_TRUE(rig.driver->Connect(FromSeconds(10), [&] { rig.Tick(); }));
  ASSERT_TRUE(rig.driver->SetVelocity(0.2, 0.0));
  rig.Run(0.5);
  rig.driver_end->set_wedged(true);  // SIPs still arrive; nothing the driver writes goes out
  EXPECT_TRUE(rig.driver->SetVelocity(0.3, 0.0)) << "a write timeout is a lost link, not an error";
  EXPECT_FALSE(rig.driver->connected());
  EXPECT_TRUE(rig.driver->LostSince().has_value());
  EXPECT_EQ(rig.driver->stats().write_timeouts, 1);
  rig.Run(3.0);  // SIPs arriving do not end the outage while writes fail
  EXPECT_FALSE(rig.driver->connected());
  EXPECT_FALSE(rig.driver->ReadOdometry());
  EXPECT_EQ(rig.base.v(), 0.0);  // the robot's watchdog stopped it: no command reached it
  EXPECT_EQ(rig.emulator->stats().watchdog_stops, 1);
  EXPECT_THAT(rig.driver->DiagnoseSilence(), ::testing::HasSubstr("did not complete within"));
  rig.driver_end->set_wedged(false);
  rig.Run(1.0);
  EXPECT_TRUE(rig.driver->connected());
  EXPECT_EQ(rig.driver->stats().connections, 1);  // the robot kept the session open
  ASSERT_TRUE(rig.driver->SetVelocity(0.2, 0.0));
  rig.Run(0.2);
  EXPECT_EQ(rig.base.v(), 0.2);
}

TEST(P2osDriverTest, AVanishedDeviceIsReopenedWhenItComesBack) {
  MemoryRig rig;
  ASSERT_TRUE(rig.driver->Connect(FromSeconds(10), [&] { rig.Tick(); }));
  ASSERT_TRUE(rig.driver->SetVelocity(0.2, 0.0));
  rig.Run(0.5);
  const double before = rig.driver->ReadOdometry()->T_odom_base.x;
  rig.driver_end->set_vanished(true);
  rig.Run(2.0);
  EXPECT_FALSE(rig.driver->connected());
  EXPECT_TRUE(rig.driver->LostSince().has_value());
  EXPECT_EQ(rig.driver->stats().link_breaks, 1);
  EXPECT_THAT(rig.driver->DiagnoseSilence(), ::testing::HasSubstr("the device vanished"));
  rig.driver_end->set_vanished(false);  // plugged back in
  rig.Run(1.5);
  EXPECT_TRUE(rig.driver->connected());
  EXPECT_EQ(rig.driver->stats().reopens, 1);
  EXPECT_FALSE(rig.driver->LostSince().has_value());
  // The robot drove on at 0.2 m/s until its watchdog stopped it; odometry did not jump back.
  EXPECT_GT(rig.driver->ReadOdometry()->T_odom_base.x, before);
  EXPECT_NEAR(rig.driver->ReadOdometry()->T_odom_base.x, rig.base.pose().x, 0.03);
}

TEST(P2osDriverTest, ASocketWhoseOtherEndClosedIsAnError) {
  Rig rig;
  ASSERT_TRUE(rig.Connect());
  rig.robot_end.reset();
  auto result = rig.driver->Service();
  ASSERT_FALSE(result);
  EXPECT_THAT(result.error().message, ::testing::HasSubstr("the other end closed the link"));
}

TEST(P2osDriverTest, AGapInTheSipsStopsTheRobotWithinHalfASecond) {
  MemoryRig rig;
  ASSERT_TRUE(rig.driver->Connect(FromSeconds(10), [&] { rig.Tick(); }));
  ASSERT_TRUE(rig.driver->SetVelocity(0.2, 0.0));
  rig.Run(0.5);
  // SIPs stop arriving; commands still reach the robot.
  rig.driver_end->set_filter([](std::span<const std::uint8_t>, std::deque<std::uint8_t>&) {});
  const Timestamp lost = rig.clock.Now();
  while (rig.base.v() != 0.0 && ToSeconds(rig.clock.Now() - lost) < 2.0) rig.Run(0.01);
  EXPECT_LE(ToSeconds(rig.clock.Now() - lost), 0.5);
  EXPECT_EQ(rig.driver->stats().holds, 1);
  EXPECT_FALSE(rig.driver->connected());
  EXPECT_FALSE(rig.driver->SetVelocity(0.2, 0.0));  // no motion on stale odometry
  rig.driver_end->set_filter(nullptr);
  rig.Run(0.3);
  EXPECT_TRUE(rig.driver->connected());  // the same session: SIPs resumed within the timeout
  EXPECT_EQ(rig.driver->stats().resyncs, 0);
  EXPECT_TRUE(rig.driver->SetVelocity(0.2, 0.0));
}

TEST(SerialPortTest, MissingDeviceIsNotFound) {
  auto port = robot::OpenSerialPort("/dev/floornav-no-such-tty", 9600);
  ASSERT_FALSE(port);
  EXPECT_EQ(port.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(robot::OpenSerialPort("/dev/null", 12345).error().code, ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace floornav::sim

namespace floornav::sim {
namespace {

TEST(P2osSimRobotTest, ASimulatedBaseIsDrivenThroughTheWireProtocol) {
  ManualClock clock;
  robot::testing::ExactBase base = FakeBase();
  auto robot = P2osSimRobot::Create(base, clock, [&] {
    clock.Advance(FromSeconds(0.01));
    base.Step(0.01);
  });
  ASSERT_TRUE(robot) << robot.error().message;
  ASSERT_TRUE((*robot)->SetVelocity(0.25, 0.0));
  EXPECT_NEAR(base.v(), 0.25, 1e-9);  // the command crossed the link at once
  for (int i = 0; i < 200; ++i) {
    clock.Advance(FromSeconds(0.01));
    base.Step(0.01);
    ASSERT_TRUE((*robot)->Pump());
  }
  auto odometry = (*robot)->ReadOdometry();
  ASSERT_TRUE(odometry);
  EXPECT_NEAR(odometry->T_odom_base.x, 0.5, 0.04);
  EXPECT_EQ((*robot)->SonarLayout().size(), 16u);
}

}  // namespace
}  // namespace floornav::sim
