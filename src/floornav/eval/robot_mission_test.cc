// The real robot's mission (DriveRobotMission) against the P2OS emulator through floornav's
// P2OS driver, on a manual clock: link dropouts in mid-mission, short (ridden through) and long
// (the mission ends, the motors stopped). An exact differential drive stands for the robot and
// no camera frames arrive, so the map stays unknown and is planned through as free space.
#include "floornav/eval/robot_mission.h"

#include <gtest/gtest.h>

#include "floornav/robot/testing/exact_base.h"
#include "floornav/sim/camera_model.h"
#include "floornav/sim/p2os_emulator.h"

namespace floornav::eval {
namespace {

using robot::testing::ExactBase;

class NoCamera final : public robot::CameraSource {
 public:
  Expected<robot::Frame> Capture() override {
    return MakeError(ErrorCode::kNotFound, "no camera in this test");
  }
};

// The driver and the emulated robot over a socket pair; the mission's waits step them.
struct RobotRig {
  explicit RobotRig(sim::P2osEmulatorOptions robot_options = {}) {
    auto pair = robot::MakeLinkPair();
    EXPECT_TRUE(pair);
    robot_end = std::move(pair->second);
    emulator = std::make_unique<sim::P2osEmulator>(base, robot_options);
    driver = std::make_unique<robot::P2osRobot>(std::move(pair->first), clock);
    EXPECT_TRUE(driver->Connect(FromSeconds(5), [this] { Tick(); }));
  }
  void Tick() {
    clock.Advance(FromSeconds(0.01));
    base.Step(0.01);
    ASSERT_TRUE(emulator->Service(clock.Now(), *robot_end));
  }
  // Runs the mission; the link drops `drop_after_s` into it for `drop_for_s`.
  Expected<RobotMissionRun> Mission(Point2 goal, double drop_after_s, double drop_for_s) {
    RobotMissionOptions options;
    options.goal = goal;
    options.timeout_s = 60;
    const Timestamp drop_at = clock.Now() + FromSeconds(drop_after_s);
    emulator->DropLink(drop_at, drop_for_s);
    RobotMissionIo io{clock, *driver, camera,
                      [this](Timestamp until) {
                        while (clock.Now() < until) Tick();
                      },
                      9600};
    auto run = DriveRobotMission(options, RunConfig{},
                                 sim::TrueFloorCamera(sim::SimCameraOptions{}), io, false);
    for (int i = 0; i < 10; ++i) Tick();  // the last STOP crosses the link
    return run;
  }

  ManualClock clock;
  ExactBase base;
  NoCamera camera;
  std::unique_ptr<robot::FdByteLink> robot_end;
  std::unique_ptr<sim::P2osEmulator> emulator;
  std::unique_ptr<robot::P2osRobot> driver;
};

TEST(RobotMissionTest, ReachesItsGoalThroughAThreeSecondDropout) {
  RobotRig rig;
  auto run = rig.Mission({3.0, 0.0}, 3.0, 3.0);
  ASSERT_TRUE(run) << run.error().message;
  ASSERT_TRUE(run->outcome) << run->outcome.error().message;
  const RobotMissionReport& r = run->report;
  EXPECT_TRUE(r.reached) << r.status;
  ASSERT_EQ(r.link.outages.size(), 1u);
  EXPECT_TRUE(r.link.outages[0].recovered);
  EXPECT_NEAR(r.link.outages[0].start_s, 3.0, 0.2);
  EXPECT_GT(r.link.outages[0].duration_s, 2.9);
  EXPECT_LT(r.link.outages[0].duration_s, 4.5);
  EXPECT_EQ(r.link.resyncs, 1);
  // The robot kept its session open through the outage: taken up again, counters and all.
  EXPECT_EQ(r.link.odometry_rebases, 0);
  // Continuous odometry: the goal reached in odometry is the goal reached on the ground.
  EXPECT_NEAR(rig.base.pose().x, 3.0, 0.25);
  EXPECT_NEAR(rig.base.pose().y, 0.0, 0.25);
  EXPECT_EQ(rig.base.v(), 0.0);
  // The navigator held: no cycle of the outage moved the robot on the navigator's command.
  bool saw_down = false;
  for (const RobotSensorRow& row : run->sensors) saw_down |= !row.link_up;
  EXPECT_TRUE(saw_down);
  int paused = 0;
  for (const TrajectoryRow& row : run->rows) {
    if (row.mode != nav::Mode::kPaused) continue;
    ++paused;
    EXPECT_EQ(row.command.linear_mps, 0.0);
  }
  EXPECT_GE(paused, 15);  // from the driver noticing the silence (1 s) to the robot back
  EXPECT_NEAR(r.link.sip_rate_hz, 10.0 * (r.time_s - 3.5) / r.time_s, 1.5);
  EXPECT_GT(r.link.link_load, 0.5);  // 16 sonar readings a SIP at 9600 baud
}

TEST(RobotMissionTest, ALongDropoutEndsTheMissionClearlyWithTheMotorsStopped) {
  RobotRig rig;
  auto run = rig.Mission({6.0, 0.0}, 3.0, 20.0);
  ASSERT_TRUE(run) << run.error().message;
  ASSERT_FALSE(run->outcome);
  EXPECT_EQ(run->outcome.error().code, ErrorCode::kTimeout);
  const RobotMissionReport& r = run->report;
  EXPECT_FALSE(r.reached);
  EXPECT_NE(r.status.find("link lost"), std::string::npos) << r.status;
  EXPECT_NE(r.status.find("10 s"), std::string::npos) << r.status;
  ASSERT_EQ(r.link.outages.size(), 1u);
  EXPECT_FALSE(r.link.outages[0].recovered);
  EXPECT_NEAR(r.link.outages[0].duration_s, 10.0, 0.3);
  EXPECT_LT(r.time_s, 14.5);
  EXPECT_EQ(rig.base.v(), 0.0);  // the robot's watchdog stopped it
  EXPECT_EQ(rig.emulator->stats().watchdog_stops, 1);
}

}  // namespace
}  // namespace floornav::eval
