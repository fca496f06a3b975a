#include "floornav/nav/floor_odometry.h"

#include <gtest/gtest.h>

#include <cmath>

#include "floornav/sim/camera_model.h"
#include "floornav/sim/simulator.h"

namespace floornav::nav {
namespace {

// Frames of the office world (speckled floor, camera noise and blur) for a base driven with
// (linear, angular) from `start`: each frame with the true motion since the previous one.
struct Step {
  cv::Mat bgr;
  cv::Mat floor_mask;  // ground-truth floor labels
  Pose2 true_prev_cur;
};

std::vector<Step> Drive(const Pose2& start, double linear, double angular, int frames,
                        const std::string& floor_texture = "",
                        const sim::SimCameraOptions& camera = {}) {
  sim::World world = sim::MakeOfficeWorld();
  if (!floor_texture.empty()) {
    world.floor.texture = floor_texture;
    world.floor.texture_contrast = 0.0;
    world.floor.gloss = 0.0;
  }
  world.people.clear();
  world.start = start;
  sim::SimulatorOptions so;
  so.odometry = {};
  so.camera = camera;
  sim::Simulator sim(world, so);
  std::vector<Step> steps;
  Pose2 prev = sim.TruePose();
  for (int i = 0; i < frames; ++i) {
    Step s;
    s.bgr = sim.Capture()->bgr;
    s.floor_mask = sim.LastRender().labels == sim::kLabelFloor;
    s.true_prev_cur = Inverse(prev) * sim.TruePose();
    prev = sim.TruePose();
    steps.push_back(std::move(s));
    (void)sim.SetVelocity(linear, angular);
    sim.Step(FromSeconds(0.2));
  }
  return steps;
}

// Odometry with the systematic error of an uncalibrated base: 3% too much turning.
Pose2 BadOdometry(const Pose2& truth) { return {truth.x, truth.y, truth.yaw_rad * 1.03 + 0.004}; }

struct Errors {
  int accepted = 0;
  double max_yaw_error = 0.0;
  double max_xy_error = 0.0;
  double sum_yaw_error = 0.0;  // signed: the drift left over the run
};

Errors Measure(const std::vector<Step>& steps, FloorOdometryOptions o = {},
               const sim::SimCameraOptions& camera_options = {}) {
  o.enabled = true;
  const camera::FloorCamera camera = sim::TrueFloorCamera(camera_options);
  FloorOdometry vo(camera, o);
  Errors e;
  for (const Step& s : steps) {
    const FloorMotion m = vo.Observe(s.bgr, s.floor_mask, BadOdometry(s.true_prev_cur));
    if (!m.accepted) continue;
    ++e.accepted;
    const double yaw = AngleDifference(m.T_prev_cur.yaw_rad, s.true_prev_cur.yaw_rad);
    e.max_yaw_error = std::max(e.max_yaw_error, std::abs(yaw));
    e.sum_yaw_error += yaw;
    e.max_xy_error = std::max(e.max_xy_error,
                              Distance(m.T_prev_cur.translation(), s.true_prev_cur.translation()));
  }
  return e;
}

TEST(FloorOdometryTest, MeasuresTurnsInPlaceFarBetterThanBadOdometry) {
  // The middle of the south-west room, turning at 0.6 rad/s: 0.12 rad per frame.
  const auto steps = Drive({4.0, 3.5, 0.3}, 0.0, 0.6, 26);
  const Errors e = Measure(steps);
  EXPECT_GE(e.accepted, 23);
  // Odometry is 0.0076 rad wrong per frame here (3% of 0.12 + 0.004).
  EXPECT_LT(e.max_yaw_error, 0.002);
  EXPECT_LT(std::abs(e.sum_yaw_error), 0.01);  // a full turn, against 0.2 rad by odometry
  EXPECT_LT(e.max_xy_error, 0.01);
}

TEST(FloorOdometryTest, AFastTurnFromAPoorStartEndsInTheRightMinimum) {
  // 0.8 rad/s: 0.16 rad per frame, and odometry 0.02 rad off each frame, alternately early and
  // late (the simulated base's heading noise in one such frame is 0.008 rad sd): 2.3 cm at the
  // middle of the patch, more than the fine patch's reach, so the coarse levels must bring it in.
  const auto steps = Drive({4.0, 3.5, 0.3}, 0.0, 0.8, 30);
  FloorOdometryOptions o;
  o.enabled = true;
  auto run = [&](int levels) {
    o.levels = levels;
    FloorOdometry vo(sim::TrueFloorCamera(sim::SimCameraOptions{}), o);
    Errors e;
    double sign = 1.0;
    for (const Step& s : steps) {
      const Pose2 odometry{s.true_prev_cur.x, s.true_prev_cur.y,
                           s.true_prev_cur.yaw_rad + 0.02 * (sign = -sign)};
      const FloorMotion m = vo.Observe(s.bgr, s.floor_mask, odometry);
      if (!m.accepted) continue;
      ++e.accepted;
      const double yaw = AngleDifference(m.T_prev_cur.yaw_rad, s.true_prev_cur.yaw_rad);
      e.max_yaw_error = std::max(e.max_yaw_error, std::abs(yaw));
      e.sum_yaw_error += yaw;
    }
    return e;
  };
  const Errors pyramid = run(3);
  EXPECT_GE(pyramid.accepted, 27);
  EXPECT_LT(pyramid.max_yaw_error, 0.002);
  EXPECT_LT(std::abs(pyramid.sum_yaw_error), 0.02);  // 4.6 rad of turning
  const Errors fine_only = run(1);
  EXPECT_GT(fine_only.max_yaw_error, 0.005);  // some frames end in a wrong minimum
}

TEST(FloorOdometryTest, MeasuresDrivingAndArcs) {
  const Errors straight = Measure(Drive({2.0, 3.0, 0.0}, 0.4, 0.0, 20));
  EXPECT_GE(straight.accepted, 18);
  EXPECT_LT(straight.max_yaw_error, 0.002);
  const Errors arc = Measure(Drive({2.0, 2.0, 0.0}, 0.3, 0.3, 20));
  EXPECT_GE(arc.accepted, 18);
  EXPECT_LT(arc.max_yaw_error, 0.002);
  EXPECT_LT(arc.max_xy_error, 0.01);
}

// The same 0.025 rad disagreement with the odometry: accepted in a turn (the odometry's
// heading error grows with its rotation), refused driving straight, where odometry is good to a
// fraction of a milliradian a frame and such a fit is pulled by something moving in the patch.
TEST(FloorOdometryTest, ALargeCorrectionIsRefusedDrivingStraightAndAcceptedInATurn) {
  auto observe = [](const std::vector<Step>& steps) {
    FloorOdometryOptions o;
    o.enabled = true;
    FloorOdometry vo(sim::TrueFloorCamera(sim::SimCameraOptions{}), o);
    int accepted = 0;
    std::string reason;
    for (const Step& s : steps) {
      const Pose2 odometry = {s.true_prev_cur.x, s.true_prev_cur.y,
                              s.true_prev_cur.yaw_rad + 0.025};
      const FloorMotion m = vo.Observe(s.bgr, s.floor_mask, odometry);
      accepted += m.accepted;
      if (!m.accepted && std::string(m.reason) != "first frame") reason = m.reason;
    }
    return std::make_pair(accepted, reason);
  };
  const auto [turn_accepted, turn_reason] = observe(Drive({4.0, 3.5, 0.3}, 0.0, 0.6, 8));
  EXPECT_GE(turn_accepted, 6) << turn_reason;  // 0.12 rad a frame: up to 0.05 rad allowed
  const auto [straight_accepted, straight_reason] = observe(Drive({2.0, 3.0, 0.0}, 0.4, 0.0, 8));
  EXPECT_EQ(straight_accepted, 0);
  EXPECT_EQ(straight_reason, "too far from odometry");
  FloorOdometryOptions o;
  EXPECT_DOUBLE_EQ(FloorOdometry(sim::TrueFloorCamera(sim::SimCameraOptions{}), o).MaxYawStep(0.0),
                   o.max_yaw_step_still_rad);
}

TEST(FloorOdometryTest, ALensWithStrongDistortionIsFollowed) {
  // A wide-angle lens's barrel distortion (0.1 of the radius at the image corners): the patch
  // must be sampled through the lens model, else the turn reads wrong at the patch's sides.
  sim::SimCameraOptions lens;
  lens.distortion = {-0.3, 0.1, 0.001, -0.001, 0.0};
  const auto steps = Drive({4.0, 3.5, 0.3}, 0.0, 0.6, 20, "", lens);
  const Errors e = Measure(steps, {}, lens);
  EXPECT_GE(e.accepted, 18);
  EXPECT_LT(e.max_yaw_error, 0.001);  // measured 0.22 mrad
  EXPECT_LT(e.max_xy_error, 0.005);
  // The same frames read through a lens-free model of the camera are refused or wrong
  // (measured: 3.4 mrad).
  sim::SimCameraOptions no_lens = lens;
  no_lens.distortion.clear();
  const Errors wrong = Measure(steps, {}, no_lens);
  EXPECT_TRUE(wrong.accepted < 10 || wrong.max_yaw_error > 0.002)
      << wrong.accepted << " accepted, max error " << wrong.max_yaw_error;
}

TEST(FloorOdometryTest, RefusesAViewWithoutFloorAndAFeaturelessFloor) {
  // Facing the south wall from 0.7 m: the patch is wall, not floor.
  const Errors wall = Measure(Drive({4.0, 0.75, -kPi / 2}, 0.0, 0.0, 4));
  EXPECT_EQ(wall.accepted, 0);
  // A plain floor without any texture: nothing to align (only sensor noise).
  const auto plain = Drive({4.0, 3.5, 0.3}, 0.0, 0.6, 6, "plain");
  FloorOdometryOptions o;
  o.enabled = true;
  FloorOdometry vo(sim::TrueFloorCamera(sim::SimCameraOptions{}), o);
  int accepted = 0;
  std::string reason;
  for (const Step& s : plain) {
    const FloorMotion m = vo.Observe(s.bgr, s.floor_mask, BadOdometry(s.true_prev_cur));
    accepted += m.accepted;
    if (!m.accepted) reason = m.reason;
  }
  EXPECT_EQ(accepted, 0);
  EXPECT_EQ(reason, "floor texture too weak");
}

TEST(FloorOdometryTest, TheFirstFrameAndBadImagesAreRefusedWithAReason) {
  FloorOdometryOptions o;
  o.enabled = true;
  FloorOdometry vo(sim::TrueFloorCamera(sim::SimCameraOptions{}), o);
  const auto steps = Drive({4.0, 3.5, 0.3}, 0.0, 0.3, 2);
  EXPECT_STREQ(vo.Observe(steps[0].bgr, {}, {}).reason, "first frame");
  const FloorMotion small = vo.Observe(cv::Mat(10, 10, CV_8UC3), {}, {});
  EXPECT_FALSE(small.accepted);
  EXPECT_STREQ(small.reason, "image or mask does not match the camera");
  // After a refused image the next frame starts again.
  EXPECT_STREQ(vo.Observe(steps[1].bgr, {}, {}).reason, "first frame");
}

TEST(FloorOdometryOptionsTest, BadValuesAreRejected) {
  FloorOdometryOptions o;
  EXPECT_TRUE(Validate(o).has_value());
  o.far_m = o.near_m;
  EXPECT_FALSE(Validate(o).has_value());
  o = {};
  o.cell_m = 0.5;  // fewer than 8 cells a side
  EXPECT_FALSE(Validate(o).has_value());
  o = {};
  o.min_valid_fraction = 0.0;
  EXPECT_FALSE(Validate(o).has_value());
  o = {};
  o.levels = 0;
  EXPECT_FALSE(Validate(o).has_value());
  o.levels = 6;  // the coarsest patch would have fewer than 8 cells a side
  EXPECT_FALSE(Validate(o).has_value());
}

}  // namespace
}  // namespace floornav::nav
