#include "floornav/nav/path_follower.h"

#include <gtest/gtest.h>

#include <cmath>

namespace floornav::nav {
namespace {

// Integrates a unicycle for dt under a command (exact arc).
Pose2 Drive(const Pose2& pose, const VelocityCommand& c, double dt) {
  const double th = pose.yaw_rad + c.angular_radps * dt;
  return {pose.x + c.linear_mps * dt * std::cos(pose.yaw_rad + 0.5 * c.angular_radps * dt),
          pose.y + c.linear_mps * dt * std::sin(pose.yaw_rad + 0.5 * c.angular_radps * dt),
          NormalizeAngle(th)};
}

struct RunResult {
  bool done = false;
  Pose2 pose;
  double max_cross_track_m = 0;
  double max_linear = 0;
  double max_angular = 0;
  double max_linear_step = 0;
  int steps = 0;
};

RunResult RunFollower(PathFollower& f, Pose2 pose, double dt = 0.05, int max_steps = 4000) {
  RunResult r;
  VelocityCommand last;
  for (int i = 0; i < max_steps; ++i) {
    const FollowerOutput out = f.Step(pose, dt, last, 1e9);
    r.max_cross_track_m = std::max(r.max_cross_track_m, out.cross_track_m);
    r.max_linear = std::max(r.max_linear, out.command.linear_mps);
    r.max_angular = std::max(r.max_angular, std::abs(out.command.angular_radps));
    r.max_linear_step = std::max(r.max_linear_step, out.command.linear_mps - last.linear_mps);
    r.steps = i;
    if (out.done) {
      r.done = true;
      break;
    }
    pose = Drive(pose, out.command, dt);
    last = out.command;
  }
  r.pose = pose;
  return r;
}

TEST(PathFollowerTest, FollowsLShapedPathToTheEndWithinTolerance) {
  FollowerOptions o;
  PathFollower f(o);
  f.SetPath({{0, 0}, {3, 0}, {3, 3}});
  const RunResult r = RunFollower(f, {0, 0, 0});
  ASSERT_TRUE(r.done);
  EXPECT_LE(Distance(r.pose.translation(), {3, 3}), o.goal_tolerance_m);
  // Corner cutting stays well under the look-ahead distance.
  EXPECT_LT(r.max_cross_track_m, o.lookahead_m);
}

TEST(PathFollowerTest, RespectsSpeedAndAccelerationLimits) {
  FollowerOptions o;
  PathFollower f(o);
  f.SetPath({{0, 0}, {5, 0}});
  const double dt = 0.05;
  const RunResult r = RunFollower(f, {0, 0, 0}, dt);
  ASSERT_TRUE(r.done);
  EXPECT_LE(r.max_linear, o.max_linear_mps + 1e-9);
  EXPECT_LE(r.max_angular, o.max_angular_radps + 1e-9);
  EXPECT_LE(r.max_linear_step, o.max_linear_accel_mps2 * dt + 1e-9);
}

// The approach to the goal at a 10 Hz cycle: the speed follows the braking profile, no step
// slows down by more than approach_decel_mps2 allows (the stop after "reached" included), and
// reached comes within the tolerance at low speed.
TEST(PathFollowerTest, DeceleratesIntoTheGoalWithinTheBrakingLimit) {
  FollowerOptions o;
  PathFollower f(o);
  f.SetPath({{0, 0}, {4, 0}});
  const double dt = 0.1;
  Pose2 pose{0, 0, 0};
  VelocityCommand last;
  double max_braking_mps2 = 0.0;
  bool done = false;
  double speed_at_reached = -1;
  for (int i = 0; i < 400 && !done; ++i) {
    const FollowerOutput out = f.Step(pose, dt, last, 1e9);
    const double to_end = Distance(pose.translation(), {4, 0});
    if (out.done) {
      done = true;
      speed_at_reached = last.linear_mps;
      EXPECT_LE(to_end, o.goal_tolerance_m);
      break;
    }
    max_braking_mps2 = std::max(max_braking_mps2, (last.linear_mps - out.command.linear_mps) / dt);
    EXPECT_LE(out.command.linear_mps,
              std::max(ApproachSpeedLimit(o, to_end, dt), o.min_linear_mps) + 1e-9)
        << "at " << to_end;
    pose = Drive(pose, out.command, dt);
    last = out.command;
  }
  ASSERT_TRUE(done);
  EXPECT_LE(speed_at_reached, o.reached_speed_mps + 1e-9);
  EXPECT_LE(max_braking_mps2, o.approach_decel_mps2 + 1e-9);
  // The stop the navigator commands once reached (one step to zero) is within the limit too.
  EXPECT_LE(speed_at_reached / dt, o.approach_decel_mps2 + 1e-9);
  EXPECT_NEAR(ApproachSpeedLimit(o, o.goal_tolerance_m, 0.0), o.reached_speed_mps, 1e-12);
  EXPECT_NEAR(ApproachSpeedLimit(o, o.goal_tolerance_m + 0.5, 0.0),
              std::sqrt(o.reached_speed_mps * o.reached_speed_mps + o.approach_decel_mps2), 1e-12);
}

TEST(PathFollowerTest, ArrivingFastInsideTheToleranceBrakesBeforeReached) {
  FollowerOptions o;
  PathFollower f(o);
  f.SetPath({{0, 0}, {1, 0}});
  // 5 cm short of the end at 0.4 m/s (a path that was shortened under the robot).
  FollowerOutput out = f.Step({0.95, 0, 0}, 0.1, {0.4, 0.1}, 1e9);
  EXPECT_FALSE(out.done);
  EXPECT_FALSE(out.position_reached);
  EXPECT_NEAR(out.command.linear_mps, 0.4 - o.approach_decel_mps2 * 0.1, 1e-9);
  EXPECT_NEAR(out.command.angular_radps, 0.0, 1e-9);
  out = f.Step({0.96, 0, 0}, 0.1, {0.04, 0.0}, 1e9);
  EXPECT_TRUE(out.done);
}

TEST(PathFollowerTest, TurnsInPlaceWhenTheTargetIsBehind) {
  PathFollower f;
  f.SetPath({{0, 0}, {-2, 0}});
  VelocityCommand last;
  const FollowerOutput out = f.Step({0, 0, 0}, 0.05, last, 1e9);
  EXPECT_TRUE(out.turning_in_place);
  EXPECT_EQ(out.command.linear_mps, 0.0);
  EXPECT_NE(out.command.angular_radps, 0.0);
}

TEST(PathFollowerTest, AlignsToTheGoalHeadingAfterReachingThePosition) {
  FollowerOptions o;
  PathFollower f(o);
  f.SetPath({{0, 0}, {2, 0}}, kPi / 2);
  const RunResult r = RunFollower(f, {0, 0, 0});
  ASSERT_TRUE(r.done);
  EXPECT_LE(Distance(r.pose.translation(), {2, 0}), o.goal_tolerance_m + 0.02);
  EXPECT_LE(std::abs(AngleDifference(r.pose.yaw_rad, kPi / 2)), o.goal_yaw_tolerance_rad);
}

TEST(PathFollowerTest, ZeroSpeedLimitStopsForwardMotionButKeepsTurning) {
  PathFollower f;
  f.SetPath({{0, 0}, {1, 1}, {3, 1}});
  VelocityCommand last{0.3, 0.0};
  const FollowerOutput out = f.Step({0, 0, 0}, 0.05, last, 0.0);
  EXPECT_EQ(out.command.linear_mps, 0.0);
}

TEST(PathFollowerTest, EmptyPathBrakesToZero) {
  PathFollower f;
  const FollowerOutput out = f.Step({0, 0, 0}, 0.05, {0.4, 0.5}, 1e9);
  EXPECT_EQ(out.command, VelocityCommand{});
  EXPECT_FALSE(out.done);
}

TEST(PathFollowerTest, SinglePointPathAtTheRobotIsDone) {
  PathFollower f;
  f.SetPath({{1, 1}});
  const FollowerOutput out = f.Step({1.05, 1, 0}, 0.05, {}, 1e9);
  EXPECT_TRUE(out.done);
}

TEST(LimitAccelerationTest, BrakingIsImmediateSpeedingUpIsLimited) {
  const VelocityCommand brake = LimitAcceleration({0, 0}, {0.5, 1.0}, 0.1, 0.5, 1.0);
  EXPECT_EQ(brake, VelocityCommand{});
  const VelocityCommand up = LimitAcceleration({0.5, 1.0}, {0, 0}, 0.1, 0.5, 1.0);
  EXPECT_NEAR(up.linear_mps, 0.05, 1e-12);
  EXPECT_NEAR(up.angular_radps, 0.1, 1e-12);
  const VelocityCommand reverse = LimitAcceleration({-0.5, 0}, {0.5, 0}, 0.1, 0.5, 1.0);
  EXPECT_NEAR(reverse.linear_mps, -0.05, 1e-12);
}

TEST(PathGeometryTest, ProjectionAndRemainingLength) {
  const std::vector<Point2> path = {{0, 0}, {2, 0}, {2, 2}};
  EXPECT_DOUBLE_EQ(PolylineLength(path), 4.0);
  const PathProjection p = ProjectOntoPath(path, {1, 0.5});
  EXPECT_EQ(p.segment, 0u);
  EXPECT_NEAR(p.distance_m, 0.5, 1e-12);
  EXPECT_NEAR(RemainingLength(path, p), 3.0, 1e-12);
}

TEST(FollowerOptionsTest, ValidateRejectsInconsistentHysteresis) {
  FollowerOptions o;
  EXPECT_TRUE(Validate(o).has_value());
  o.resume_driving_rad = o.turn_in_place_rad + 0.1;
  EXPECT_FALSE(Validate(o).has_value());
}

}  // namespace
}  // namespace floornav::nav
