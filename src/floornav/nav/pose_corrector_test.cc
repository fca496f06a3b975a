#include "floornav/nav/pose_corrector.h"

#include <gtest/gtest.h>

#include <cstring>

#include "floornav/nav/navigator.h"
#include "floornav/sim/camera_model.h"

namespace floornav::nav {
namespace {

PoseCorrector Corrector(TrackingOptions tracking = {}, WallHeadingOptions walls = {}) {
  return PoseCorrector(sim::TrueFloorCamera(sim::SimCameraOptions{}), tracking, walls,
                       FloorOdometryOptions{});
}

void ExpectNear(const Pose2& a, const Pose2& b) {
  EXPECT_NEAR(a.x, b.x, 1e-9);
  EXPECT_NEAR(a.y, b.y, 1e-9);
  EXPECT_NEAR(AngleDifference(a.yaw_rad, b.yaw_rad), 0.0, 1e-9);
}

TEST(PoseFramesTest, MovingTheBaseMovesMapToOdomAndKeepsTheLocalMapRigidToTheMap) {
  PoseFrames f;
  f.T_odom_base = {1.0, 0.5, 0.3};
  f.T_map_odom = {2.0, -1.0, 0.1};
  f.T_map_base = f.T_map_odom * f.T_odom_base;
  f.T_local_odom = {0.5, 0.5, -0.2};
  const Pose2 T_map_local = f.T_map_odom * Inverse(f.T_local_odom);
  const Pose2 odom_before = f.T_odom_base;
  const Pose2 target{3.0, 0.0, 0.5};
  f.MoveBase(target);
  ExpectNear(f.T_map_base, target);
  ExpectNear(f.T_map_odom * f.T_odom_base, target);
  ExpectNear(f.T_odom_base, odom_before);  // odometry is never corrected
  ExpectNear(f.T_map_odom * Inverse(f.T_local_odom), T_map_local);
}

TEST(PoseCorrectorTest, TheGateSaysWhyAFrameIsNotTracked) {
  mapping::VoteGrid live;
  CorrectionInputs in;
  in.live = &live;
  {
    const CorrectionGate g = Corrector().Gate(in);
    EXPECT_TRUE(g.track);
    EXPECT_EQ(g.no_track_reason, nullptr);
  }
  in.blocked = true;
  EXPECT_STREQ(Corrector().Gate(in).no_track_reason, "obstacle at the bumper");
  in.blocked = false;
  in.front_near_stop = true;
  EXPECT_FALSE(Corrector().Gate(in).track);
  in.front_near_stop = false;
  TrackingOptions off;
  off.enabled = false;
  EXPECT_STREQ(Corrector(off).Gate(in).no_track_reason, "tracking disabled");
}

TEST(PoseCorrectorTest, FastTurnsAreNotTrackedWithoutAReferenceMapOnly) {
  TrackingOptions o;
  o.max_turn_rate_radps = 1.0;
  mapping::VoteGrid live;
  CorrectionInputs in;
  in.live = &live;
  in.odom_angular_radps = 2.0 * o.max_turn_rate_radps;
  EXPECT_STREQ(Corrector(o).Gate(in).no_track_reason, "turning fast");
  const mapping::OccupancyGrid reference(mapping::GridGeometry{10, 10, 0.05, {0, 0}});
  in.reference = &reference;
  EXPECT_TRUE(Corrector(o).Gate(in).track);
}

TEST(PoseCorrectorTest, NotLocalizedOnlyTheLocalMapIsTrackedAndTheWallsAreNotUsed) {
  mapping::VoteGrid live, local;
  const mapping::OccupancyGrid reference(mapping::GridGeometry{10, 10, 0.05, {0, 0}});
  CorrectionInputs in;
  in.localized = false;
  in.live = &live;
  in.local = &local;
  WallHeadingOptions walls;
  walls.enabled = true;
  walls.with_reference_map = true;
  EXPECT_FALSE(Corrector({}, walls).Gate(in).track);  // no reference: no local map
  in.reference = &reference;
  const CorrectionGate g = Corrector({}, walls).Gate(in);
  EXPECT_TRUE(g.track);
  EXPECT_FALSE(g.walls);
  in.localized = true;
  EXPECT_TRUE(Corrector({}, walls).Gate(in).walls);
}

TEST(PoseCorrectorTest, AnEmptyMaskCorrectsNothing) {
  PoseCorrector c = Corrector();
  const camera::FloorCamera cam = sim::TrueFloorCamera(sim::SimCameraOptions{});
  const mapping::FrameIntegrator integrator(cam, mapping::FrameIntegratorOptions{}, 0.05);
  mapping::VoteGrid live;
  CorrectionInputs in;
  in.live = &live;
  PoseFrames f;
  f.T_odom_base = {1.0, 2.0, 0.3};
  f.T_map_base = f.T_odom_base;
  const cv::Mat mask(cam.height_px, cam.width_px, CV_8UC1, cv::Scalar(255));  // all floor
  NavigatorTimings timings;
  c.CorrectFrame(mask, integrator, in, f, timings);
  ExpectNear(f.T_map_base, f.T_odom_base);
  EXPECT_EQ(timings.track_accepted, 0);
}

}  // namespace
}  // namespace floornav::nav

namespace floornav::nav {
namespace {

robot::Odometry Reading(double t_s, const Pose2& wheels, double v, double w,
                        std::optional<double> gyro) {
  robot::Odometry o;
  o.stamp = FromSeconds(t_s);
  o.T_odom_base = wheels;
  o.linear_mps = v;
  o.angular_radps = w;
  o.gyro_yaw_rad = gyro;
  return o;
}

TEST(GyroFusionTest, WithoutAGyroTheWheelsPassBitForBit) {
  GyroFusion fusion({});
  for (int i = 0; i < 20; ++i) {
    const Pose2 p{0.1 * i, 0.01 * i * i, 0.07 * i};
    const robot::Odometry out = fusion.Fuse(Reading(0.1 * i, p, 1.0, 0.7, std::nullopt));
    EXPECT_EQ(out.T_odom_base.x, p.x);
    EXPECT_EQ(out.T_odom_base.y, p.y);
    EXPECT_EQ(out.T_odom_base.yaw_rad, p.yaw_rad);
  }
}

// The wheels overstate every turn by 10 %; the gyro has a bias it shows while standing still.
// After a rest and a drive with turns, the fused heading is the true one, the wheels' is not.
TEST(GyroFusionTest, TheHeadingIsTheGyrosLessTheBiasLearntStandingStill) {
  GyroFusion fusion({});
  const double bias = 0.01, dt = 0.1;
  double t = 0, gyro = 0, true_yaw = 0;
  Pose2 wheels;
  for (int i = 0; i < 400; ++i, t += dt) {  // 40 s still: the bias is learnt
    fusion.Fuse(Reading(t, wheels, 0, 0, gyro));
    gyro += bias * dt;
  }
  EXPECT_NEAR(fusion.bias_radps(), bias, 1e-4);
  robot::Odometry out;
  for (int i = 0; i < 300; ++i, t += dt) {  // 30 s of an arc: 0.4 m/s, 0.3 rad/s
    const double w = i < 150 ? 0.3 : -0.2;
    wheels = wheels * Pose2{0.04, 0.0, 1.1 * w * dt};
    true_yaw += w * dt;
    gyro += (w + bias) * dt;
    out = fusion.Fuse(Reading(t, wheels, 0.4, 1.1 * w, gyro));
  }
  EXPECT_NEAR(AngleDifference(out.T_odom_base.yaw_rad, true_yaw), 0.0, 0.01);
  EXPECT_GT(std::abs(AngleDifference(wheels.yaw_rad, true_yaw)), 0.1);
  // The distance driven is the wheels'.
  EXPECT_NEAR(Distance(out.T_odom_base.translation(), Point2{}),
              Distance(wheels.translation(), Point2{}), 2.0);
}

TEST(GyroFusionTest, DisabledOrInvalidOptions) {
  GyroFusionOptions off;
  off.enabled = false;
  GyroFusion fusion(off);
  fusion.Fuse(Reading(0.0, {}, 0, 0, 0.0));
  const robot::Odometry out = fusion.Fuse(Reading(0.1, {0, 0, 0.05}, 0, 0.5, 1.0));
  EXPECT_EQ(out.T_odom_base.yaw_rad, 0.05);
  GyroFusionOptions bad;
  bad.wheel_weight = 1.5;
  EXPECT_FALSE(Validate(bad));
  EXPECT_TRUE(Validate(GyroFusionOptions{}));
}

}  // namespace
}  // namespace floornav::nav
