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
