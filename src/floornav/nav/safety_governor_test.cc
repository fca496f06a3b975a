#include "floornav/nav/safety_governor.h"

#include <gtest/gtest.h>

#include <cmath>

namespace floornav::nav {
namespace {

Timestamp At(double s) { return Timestamp{FromSeconds(s)}; }

std::vector<robot::SonarTransducer> Ring() {
  std::vector<robot::SonarTransducer> ring;
  for (int i = 0; i < 16; ++i) {
    const double a = DegToRad(-180.0 + 22.5 * i);
    ring.push_back({{0.2 * std::cos(a), 0.2 * std::sin(a), a}});
  }
  return ring;
}

// Every sonar sees nothing but the one looking straight ahead (index 8), at `ahead_m`.
robot::SonarScan AheadAt(double ahead_m) {
  robot::SonarScan scan;
  scan.ranges_m.assign(16, scan.max_range_m);
  scan.ranges_m[8] = ahead_m;
  return scan;
}

TEST(SafetyGovernorTest, AScanIsForgottenOnceOlderThanMaxScanAge) {
  SafetyOptions o;
  SafetyGovernor g(o, Ring());
  EXPECT_FALSE(g.has_scan());
  g.OnScan(AheadAt(0.3), Pose2{}, At(0));
  EXPECT_TRUE(g.FrontCloserThan(o.stop_distance_m));
  g.ExpireScan(At(o.max_scan_age_s));
  EXPECT_TRUE(g.has_scan());
  g.ExpireScan(At(o.max_scan_age_s + 0.1));
  EXPECT_FALSE(g.has_scan());
  EXPECT_FALSE(g.FrontCloserThan(o.stop_distance_m));
}

TEST(SafetyGovernorTest, ABlockWaitsThenMarksThenBacksOffThenClearsAfterASecond) {
  SafetyOptions o;
  SafetyGovernor g(o, Ring());
  const double wait = o.blocked_wait_s;
  EXPECT_EQ(g.OnBlocked(At(0), false), BlockStep::kFirstStop);
  EXPECT_EQ(g.OnBlocked(At(wait / 2), false), BlockStep::kWait);
  EXPECT_EQ(g.OnBlocked(At(wait + 0.1), false), BlockStep::kMark);
  EXPECT_EQ(g.OnBlocked(At(wait + 0.2), false), BlockStep::kWait);
  EXPECT_EQ(g.OnBlocked(At(2 * wait + 0.2), false), BlockStep::kBackOff);
  EXPECT_TRUE(g.blocked());
  g.OnNotBlocked(At(2 * wait + 0.5), false);
  EXPECT_TRUE(g.blocked());  // not clear for a second yet
  g.OnNotBlocked(At(2 * wait + 1.3), false);
  EXPECT_FALSE(g.blocked());
}

TEST(SafetyGovernorTest, AnEchoComingCloserWhileTheRobotStandsIsAMoverToGiveWayTo) {
  SafetyOptions o;
  ASSERT_GT(o.give_way_s, 0.0);
  SafetyGovernor g(o, Ring());
  double t = 0.0;
  for (double ahead = 0.8; ahead >= 0.3; ahead -= 0.05, t += 0.1) {
    g.OnScan(AheadAt(ahead), Pose2{}, At(t));
    g.RecordFrontEcho(At(t), Pose2{}, 0.0, 0.0);
  }
  ASSERT_TRUE(g.MayGiveWay());
  g.StartGiveWay(At(t));
  EXPECT_TRUE(g.giving_way());
  EXPECT_FALSE(g.MayGiveWay());  // once a block
  EXPECT_EQ(g.UpdateGiveWay(At(t + 0.1), true), GiveWayState::kWaiting);
  EXPECT_EQ(g.UpdateGiveWay(At(t + 0.2), false), GiveWayState::kEnded);
  EXPECT_EQ(g.UpdateGiveWay(At(t + 0.3), true), GiveWayState::kNone);
}

TEST(SafetyGovernorTest, AWallAheadIsNoMover) {
  SafetyGovernor g(SafetyOptions{}, Ring());
  for (int i = 0; i < 10; ++i) {
    g.OnScan(AheadAt(0.3), Pose2{}, At(0.1 * i));
    g.RecordFrontEcho(At(0.1 * i), Pose2{}, 0.0, 0.0);
  }
  EXPECT_FALSE(g.MayGiveWay());
}

TEST(SafetyGovernorTest, AStallIsForwardMotionCommandedWithoutTheWheelsMoving) {
  SafetyOptions o;
  ASSERT_GT(o.stall_time_s, 0.0);
  SafetyGovernor g(o, Ring());
  EXPECT_FALSE(g.Stalled(At(0), true, 0.3, 0.0));
  EXPECT_FALSE(g.Stalled(At(o.stall_time_s / 2), true, 0.3, 0.0));
  EXPECT_TRUE(g.Stalled(At(o.stall_time_s), true, 0.3, 0.0));
  EXPECT_FALSE(g.Stalled(At(o.stall_time_s + 0.1), true, 0.3, 0.3));  // moving
  EXPECT_FALSE(g.Stalled(At(10 * o.stall_time_s), false, 0.3, 0.0));  // not driving
  EXPECT_EQ(g.BumperPoints().size(), 5u);
  EXPECT_GT(g.BumperPoints()[2].x, o.robot_front_m);
}

TEST(SafetyGovernorTest, TheSweepGuardReplacesATurnWhoseCornerWouldHit) {
  SafetyOptions o;
  SafetyGovernor g(o, Ring());
  // A point 6 cm right of the body, near the front: turning right (clockwise) sweeps the front
  // right corner into it, turning left moves the body away.
  const std::vector<Point2> points = {{0.15, -o.robot_half_width_m - 0.06}};
  const VelocityCommand right{0.0, -0.5};
  ASSERT_TRUE(g.GuardBlocks(right, points));
  const VelocityCommand instead = g.GuardSweep(right, At(0), points);
  EXPECT_FALSE(instead.linear_mps == right.linear_mps &&
               instead.angular_radps == right.angular_radps);
  EXPECT_FALSE(g.GuardBlocks(instead, points));
  const VelocityCommand left{0.0, 0.5};
  EXPECT_FALSE(g.GuardBlocks(left, points));
  const VelocityCommand kept = g.GuardSweep(left, At(0), points);
  EXPECT_EQ(kept.angular_radps, left.angular_radps);
}

}  // namespace
}  // namespace floornav::nav
