#include "floornav/nav/sonar_safety.h"

#include <gtest/gtest.h>

#include <cmath>

namespace floornav::nav {
namespace {

// Eight front sonars at -90..90 degrees on a 0.2 m radius and eight at the back, like a Pioneer.
std::vector<robot::SonarTransducer> Ring() {
  std::vector<robot::SonarTransducer> ring;
  for (double deg : {90.0, 50.0, 30.0, 10.0, -10.0, -30.0, -50.0, -90.0}) {
    const double a = DegToRad(deg);
    ring.push_back({{0.2 * std::cos(a), 0.2 * std::sin(a), a}});
  }
  for (double deg : {-90.0, -130.0, -150.0, -170.0, 170.0, 150.0, 130.0, 90.0}) {
    const double a = DegToRad(deg);
    ring.push_back({{0.2 * std::cos(a), 0.2 * std::sin(a), a}});
  }
  return ring;
}

robot::SonarScan Clear() {
  robot::SonarScan scan;
  scan.ranges_m.assign(16, scan.max_range_m);
  return scan;
}

TEST(SonarSafetyTest, ObstacleDeadAheadBelowStopDistanceBlocksForwardOnly) {
  SafetyOptions o;
  robot::SonarScan scan = Clear();
  scan.ranges_m[3] = 0.3;  // +10 degrees: 0.5 m ahead of the axle, 0.29 m from the bumper
  scan.ranges_m[4] = 0.3;
  const SafetyAssessment a = AssessScan(scan, Ring(), o);
  EXPECT_LT(a.front_clearance_m, o.stop_distance_m);
  const SafetyFilterResult fwd = FilterCommand({0.4, 0.3}, a, 0.0, o);
  EXPECT_TRUE(fwd.front_blocked);
  EXPECT_EQ(fwd.command.linear_mps, 0.0);
  EXPECT_EQ(fwd.command.angular_radps, 0.3);  // turning stays allowed
  const SafetyFilterResult back = FilterCommand({-0.1, 0.0}, a, 0.0, o);
  EXPECT_EQ(back.command.linear_mps, -0.1);  // backing out stays allowed
}

TEST(SonarSafetyTest, AnEchoSeenOnlyAtAConeEdgeIsReportedApartFromBeamCentres) {
  SafetyOptions o;
  robot::SonarScan scan = Clear();
  // +30 degrees at 0.32 m: the beam centre lies just beside the corridor (0.26 m to the
  // left), its right cone edge (22.5 degrees) in it, 0.26 m from the bumper.
  scan.ranges_m[2] = 0.32;
  const SafetyAssessment a = AssessScan(scan, Ring(), o);
  EXPECT_TRUE(FilterCommand({0.4, 0.0}, a, 0.0, o).front_blocked);
  EXPECT_TRUE(a.front_obstacles_base.empty());
  ASSERT_FALSE(a.front_edge_obstacles_base.empty());
  for (const Point2& p : a.front_edge_obstacles_base) {
    EXPECT_GT(p.x, o.robot_front_m);
    EXPECT_LE(std::abs(p.y), o.robot_half_width_m + o.corridor_margin_m);
  }
}

TEST(SonarSafetyTest, WallBesideTheRobotDoesNotBlock) {
  SafetyOptions o;
  robot::SonarScan scan = Clear();
  scan.ranges_m[0] = 0.15;  // +90 degrees: a wall 0.35 m to the left
  scan.ranges_m[1] = 0.25;  // +50: far outside the corridor sideways
  const SafetyAssessment a = AssessScan(scan, Ring(), o);
  const SafetyFilterResult r = FilterCommand({0.4, 0.0}, a, 0.4, o);
  EXPECT_FALSE(r.front_blocked);
  EXPECT_EQ(r.command.linear_mps, 0.4);
}

TEST(SonarSafetyTest, ObstacleBehindBlocksBackingUp) {
  SafetyOptions o;
  robot::SonarScan scan = Clear();
  scan.ranges_m[11] = 0.05;  // -170 degrees
  scan.ranges_m[12] = 0.05;
  const SafetyAssessment a = AssessScan(scan, Ring(), o);
  const SafetyFilterResult r = FilterCommand({-0.2, 0.0}, a, 0.0, o);
  EXPECT_TRUE(r.rear_blocked);
  EXPECT_EQ(r.command.linear_mps, 0.0);
}

TEST(SonarSafetyTest, SpeedLimitFallsMonotonicallyTowardTheStopZone) {
  SafetyOptions o;
  double previous = 1e9;
  for (double d = o.slow_distance_m + 0.5; d >= 0.0; d -= 0.05) {
    const double v = ForwardSpeedLimit(d, 0.0, 0.5, o);
    EXPECT_LE(v, previous + 1e-12);
    previous = v;
    if (d <= o.stop_distance_m) {
      EXPECT_EQ(v, 0.0);
    }
    if (d >= o.slow_distance_m) {
      EXPECT_EQ(v, 0.5);
    }
  }
}

TEST(SonarSafetyTest, NoEchoAndShortScansAreSafe) {
  SafetyOptions o;
  robot::SonarScan scan = Clear();
  scan.ranges_m.resize(3);
  scan.ranges_m[1] = std::nan("");
  const SafetyAssessment a = AssessScan(scan, Ring(), o);
  EXPECT_TRUE(std::isinf(a.front_clearance_m));
  EXPECT_FALSE(FilterCommand({0.3, 0}, a, 0.3, o).front_blocked);
}

TEST(SonarSafetyTest, DisabledSafetyPassesCommandsThrough) {
  SafetyOptions o;
  o.enabled = false;
  robot::SonarScan scan = Clear();
  scan.ranges_m[3] = 0.05;
  const SafetyAssessment a = AssessScan(scan, Ring(), o);
  EXPECT_EQ(FilterCommand({0.3, 0}, a, 0.0, o).command.linear_mps, 0.3);
}

// A wall 0.33 m to the right of the axle, parallel to the robot: the planner's growth, so the
// rear corners (0.32 m from the axle) pass it with a centimetre when turning in place.
std::vector<Point2> WallOnTheRight() {
  std::vector<Point2> points;
  for (double x = -0.8; x <= 0.8; x += 0.05) points.push_back({x, -0.33});
  return points;
}

TEST(SonarSafetyTest, TurningInPlaceTowardAWallAtTheRearCornerIsASweepCollision) {
  SafetyOptions o;
  const std::vector<Point2> wall = WallOnTheRight();
  // Turning left swings the rear right corner into the wall; turning right swings it away
  // and the front corner stays clear; driving along the wall is clear.
  EXPECT_TRUE(SweepCollides({0.0, 1.0}, wall, o));
  EXPECT_FALSE(SweepCollides({0.0, -1.0}, wall, o));
  EXPECT_FALSE(SweepCollides({0.3, 0.0}, wall, o));
  // An arc toward the wall hits it.
  EXPECT_TRUE(SweepCollides({0.3, -1.0}, wall, o));
}

TEST(SonarSafetyTest, ARobotTouchingAnObstacleMayMoveAwayFromIt) {
  SafetyOptions o;
  const std::vector<Point2> behind = {{-o.robot_rear_m - 0.01, 0.0}};
  EXPECT_FALSE(SweepCollides({0.1, 0.0}, behind, o));
  EXPECT_TRUE(SweepCollides({-0.1, 0.0}, behind, o));
  EXPECT_FALSE(SweepCollides({}, behind, o));  // standing still never collides
}

TEST(SonarSafetyTest, FootprintDistanceIsSignedAroundTheRectangle) {
  SafetyOptions o;
  EXPECT_NEAR(FootprintDistance({o.robot_front_m + 0.1, 0.0}, o), 0.1, 1e-12);
  EXPECT_NEAR(FootprintDistance({0.0, -o.robot_half_width_m - 0.2}, o), 0.2, 1e-12);
  EXPECT_NEAR(FootprintDistance({o.robot_front_m + 0.03, o.robot_half_width_m + 0.04}, o), 0.05,
              1e-12);
  EXPECT_LT(FootprintDistance({0.0, 0.0}, o), 0.0);
}

TEST(SonarSafetyTest, EchoesNearTheRobotAreKeptForTheSweepGuard) {
  SafetyOptions o;
  robot::SonarScan scan = Clear();
  scan.ranges_m[8] = 0.15;  // -90 degrees at the back: a wall beside the rear
  scan.ranges_m[0] = 3.0;   // far: not kept
  const SafetyAssessment a = AssessScan(scan, Ring(), o);
  ASSERT_EQ(a.near_points_base.size(), 3u);  // beam centre and both cone edges
  for (Point2 p : a.near_points_base) EXPECT_LE(Norm(p), o.sweep_range_m);
}

// A post 0.3 m ahead of the +10 degree sonar, seen once; then the robot drives on and the post
// falls into the gap between the cones (the scans echo nothing it could be part of).
TEST(SonarSafetyTest, TheEchoMemoryKeepsAPostTheConesNoLongerSee) {
  SafetyOptions o;
  EchoMemory memory(o);
  robot::SonarScan seen = Clear();
  seen.ranges_m[3] = 0.3;
  memory.Add(seen, Ring(), {}, 0.0);
  std::vector<Point2> now;
  memory.AppendNear({}, 0.0, now);
  ASSERT_EQ(now.size(), 3u);  // beam centre and both cone edges
  const Point2 first = now[0];

  // 0.2 m on, 1 s later, with a scan of invalid readings only: no cone speaks for the points.
  robot::SonarScan blind = Clear();
  blind.ranges_m.assign(16, 0.0);
  const Pose2 moved{0.2, 0.0, 0.0};
  memory.Add(blind, Ring(), moved, 1.0);
  std::vector<Point2> later;
  memory.AppendNear(moved, 1.0, later);
  ASSERT_EQ(later.size(), 3u);
  bool shifted = false;  // the same points, 0.2 m nearer the robot
  for (Point2 p : later) shifted |= Distance(p, first - Point2{0.2, 0.0}) < 1e-9;
  EXPECT_TRUE(shifted);
  // The sweep guard sees them: driving on would hit, backing away does not.
  EXPECT_TRUE(SweepCollides({0.3, 0.0}, later, o));
  EXPECT_FALSE(SweepCollides({-0.1, 0.0}, later, o));

  // Forgotten once older than echo_memory_s ...
  std::vector<Point2> old;
  memory.AppendNear(moved, o.echo_memory_s + 0.1, old);
  EXPECT_TRUE(old.empty());
  memory.Add(blind, Ring(), moved, o.echo_memory_s + 0.1);
  EXPECT_EQ(memory.size(), 0u);
}

TEST(SonarSafetyTest, TheEchoMemoryForgetsWhatACleanConeLooksThrough) {
  SafetyOptions o;
  EchoMemory memory(o);
  robot::SonarScan seen = Clear();
  seen.ranges_m[3] = 0.3;  // someone 0.3 m ahead of the +10 degree sonar ...
  memory.Add(seen, Ring(), {}, 0.0);
  ASSERT_EQ(memory.size(), 3u);
  memory.Add(Clear(), Ring(), {}, 0.2);  // ... walked on: the same cone echoes nothing
  EXPECT_EQ(memory.size(), 0u);
  // An echo farther than the memory's range is not kept at all.
  robot::SonarScan far = Clear();
  far.ranges_m[3] = o.echo_memory_range_m + 0.5;
  memory.Add(far, Ring(), {}, 0.4);
  EXPECT_EQ(memory.size(), 0u);
}

TEST(SonarSafetyTest, OptionsValidateAndBadEchoMemoryValuesAreRejected) {
  EXPECT_TRUE(Validate(SafetyOptions{}).has_value());
  SafetyOptions o;
  o.echo_memory_s = -1.0;
  const auto negative = Validate(o);
  ASSERT_FALSE(negative.has_value());
  EXPECT_NE(negative.error().message.find("echo_memory_s"), std::string::npos);
  o.echo_memory_s = std::nan("");
  EXPECT_FALSE(Validate(o).has_value());
  o = {};
  o.echo_memory_range_m = 0.0;
  EXPECT_FALSE(Validate(o).has_value());
  o = {};
  o.echo_memory_s = 0.0;  // off
  EXPECT_TRUE(Validate(o).has_value());
}

}  // namespace
}  // namespace floornav::nav
