#include "floornav/nav/relocalizer.h"

#include <gtest/gtest.h>

namespace floornav::nav {
namespace {

using mapping::CellState;

Timestamp At(double s) { return Timestamp{FromSeconds(s)}; }

Relocalizer Make(const RelocalizationOptions& o = {}) {
  return Relocalizer(o, localization::LocalizerOptions{}, mapping::VoteGridOptions{},
                     SafetyOptions{}, 0.5, 0.08);
}

// A 3 m x 2 m room with walls, free inside, at 0.05 m cells.
mapping::OccupancyGrid Room() {
  mapping::OccupancyGrid g(mapping::GridGeometry{60, 40, 0.05, {0.0, 0.0}});
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 60; ++x) {
      const bool wall = x == 0 || y == 0 || x == 59 || y == 39;
      g.set(x, y, wall ? CellState::kOccupied : CellState::kFree);
    }
  return g;
}

TEST(RelocalizerTest, WithoutAReferenceMapNothingIsMatched) {
  Relocalizer r = Make();
  EXPECT_EQ(r.reference(), nullptr);
  double ms = 0.0;
  const auto result = r.MatchGlobally(ms);
  ASSERT_FALSE(result.has_value());
  EXPECT_EQ(result.error().code, ErrorCode::kNotLocalized);
  EXPECT_FALSE(r.Track(At(100), PoseFrames{}, ms).has_value());
}

TEST(RelocalizerTest, AnEmptyLocalMapIsNotMatched) {
  Relocalizer r = Make();
  r.SetReference(Room(), At(0));
  ASSERT_NE(r.reference(), nullptr);
  double ms = 0.0;
  EXPECT_FALSE(r.MatchGlobally(ms).has_value());
}

TEST(RelocalizerTest, TheCellCheckPassesTheRightPlacementAndRefusesAShiftedOne) {
  const mapping::OccupancyGrid room = Room();
  const Consistency right = CheckConsistency(room, room, Pose2{});
  EXPECT_TRUE(right.Passes());
  EXPECT_DOUBLE_EQ(right.overlap, 1.0);
  const Consistency shifted = CheckConsistency(room, room, Pose2{0.6, 0.4, 0.0});
  EXPECT_FALSE(shifted.Passes());
}

TEST(RelocalizerTest, TheKidnappedRobotTurnsAFullCircleFirstAndTimesOut) {
  RelocalizationOptions o;
  o.global_timeout_s = 10.0;
  Relocalizer r = Make(o);
  r.SetReference(Room(), At(0));
  r.StartGlobal(At(0));
  double ms = 0.0;
  LocalizeTick tick = r.Step(At(0.1), PoseFrames{}, 10.0, 0.0, ms);
  EXPECT_EQ(tick.outcome, LocalizeTick::Outcome::kContinue);
  EXPECT_DOUBLE_EQ(tick.command.angular_radps, o.global_turn_radps);
  EXPECT_EQ(tick.command.linear_mps, 0.0);
  EXPECT_NE(tick.status.find("turning in place"), std::string::npos);
  r.AddMotion(0.0, 2.0 * kPi + 0.3);  // the turn is done: a match (of an empty local map)
  tick = r.Step(At(5.0), PoseFrames{}, 10.0, 0.0, ms);
  EXPECT_EQ(tick.outcome, LocalizeTick::Outcome::kContinue);
  EXPECT_EQ(r.last_reason(), "local map is empty");
  tick = r.Step(At(10.1), PoseFrames{}, 10.0, 0.0, ms);
  EXPECT_EQ(tick.outcome, LocalizeTick::Outcome::kTimedOut);
}

TEST(RelocalizerTest, TheEstimateAllowsMoreDriftAfterMoreTravel) {
  RelocalizationOptions o;
  o.estimate_base_m = 1.0;
  o.estimate_drift_per_m = 0.05;
  o.estimate_yaw_rad = 0.3;
  o.estimate_yaw_drift_per_m = 0.01;
  const Pose2 estimate{2.0, 1.0, 0.5};
  EXPECT_TRUE(AgreesWithEstimate(o, Pose2{2.9, 1.0, 0.5}, estimate, 0.0));
  EXPECT_FALSE(AgreesWithEstimate(o, Pose2{3.5, 1.0, 0.5}, estimate, 0.0));
  EXPECT_TRUE(AgreesWithEstimate(o, Pose2{3.5, 1.0, 0.5}, estimate, 20.0));  // 2 m allowed
  // A hall's self-similar twin 30 m away is never within reach of dead-reckoning.
  EXPECT_FALSE(AgreesWithEstimate(o, Pose2{32.0, 1.0, 0.5}, estimate, 100.0));
  EXPECT_FALSE(AgreesWithEstimate(o, Pose2{2.0, 1.0, 0.9}, estimate, 0.0));
  EXPECT_TRUE(AgreesWithEstimate(o, Pose2{2.0, 1.0, 0.9}, estimate, 20.0));  // 0.5 rad allowed
}

// One sonar looking along +x from the base.
std::vector<robot::SonarTransducer> OneSonarAhead() { return {robot::SonarTransducer{Pose2{}}}; }

robot::SonarScan Echo(double range_m) {
  robot::SonarScan scan;
  scan.ranges_m = {range_m};
  return scan;
}

TEST(RelocalizerTest, TheSonarContradictsAPoseWhoseMappedWallItSeesThrough) {
  const mapping::OccupancyGrid room = Room();  // walls at x = 0 and x = 2.95 m
  const Pose2 middle{1.5, 1.0, 0.0};           // 1.45 m from the east wall
  SonarCheck c = CheckSonar(room, OneSonarAhead(), Echo(1.45), middle, 0.3);
  EXPECT_EQ(c.rays, 1);
  EXPECT_EQ(c.contradicted, 0);
  // A person in front: a shorter echo is no evidence against the pose.
  c = CheckSonar(room, OneSonarAhead(), Echo(0.6), middle, 0.3);
  EXPECT_EQ(c.contradicted, 0);
  // The echo comes from 3 m away: the robot is not where a wall stands 1.45 m ahead.
  c = CheckSonar(room, OneSonarAhead(), Echo(3.0), middle, 0.3);
  EXPECT_EQ(c.contradicted, 1);
  EXPECT_DOUBLE_EQ(c.ContradictedFraction(), 1.0);
  // Looking into unknown space (outside the map): nothing to compare.
  c = CheckSonar(room, OneSonarAhead(), Echo(5.0), Pose2{3.5, 1.0, 0.0}, 0.3);
  EXPECT_EQ(c.rays, 0);
  EXPECT_EQ(c.contradicted, 0);
}

TEST(RelocalizerTest, ACorridorsWallsLeaveItsAxisUnconstrained) {
  using localization::Segment;
  // Two long walls along a corridor at 30 degrees, and a short bit of a door frame across it.
  const Point2 axis{std::cos(0.5236), std::sin(0.5236)}, across{-axis.y, axis.x};
  const std::vector<Segment> corridor = {{Point2{0, 0}, 6.0 * axis},
                                         {1.6 * across, 1.6 * across + 6.0 * axis},
                                         {2.0 * axis, 2.0 * axis + 0.2 * across}};
  const auto weak = WeakDirection(corridor, 0.25);
  ASSERT_TRUE(weak.has_value());
  EXPECT_NEAR(std::abs(weak->x * axis.x + weak->y * axis.y), 1.0, 1e-9);
  EXPECT_NEAR(Norm(*weak), 1.0, 1e-12);
  EXPECT_FALSE(WeakDirection(corridor, 0.01).has_value());  // the door frame is enough then
  // A room's walls constrain both directions.
  const std::vector<Segment> room = {{Point2{0, 0}, Point2{3, 0}},
                                     {Point2{3, 0}, Point2{3, 2}},
                                     {Point2{3, 2}, Point2{0, 2}},
                                     {Point2{0, 2}, Point2{0, 0}}};
  EXPECT_FALSE(WeakDirection(room, 0.25).has_value());
  EXPECT_FALSE(WeakDirection({}, 0.25).has_value());
}

TEST(RelocalizerTest, ACorrectionAlongTheWeakAxisIsTakenBackOut) {
  PoseFrames pose;
  pose.T_map_odom = Pose2{1.0, 2.0, 0.3};
  pose.T_odom_base = Pose2{4.0, -1.0, 0.7};
  pose.T_map_base = pose.T_map_odom * pose.T_odom_base;
  // The matcher moves the base by (0.5, 0.2) and turns it by 0.05 rad.
  const Pose2 base_moved{pose.T_map_base.x + 0.5, pose.T_map_base.y + 0.2,
                         pose.T_map_base.yaw_rad + 0.05};
  const Pose2 corrected = base_moved * Inverse(pose.T_odom_base);
  const Pose2 kept = WithoutShiftAlong(Point2{1.0, 0.0}, pose, corrected) * pose.T_odom_base;
  EXPECT_NEAR(kept.x, pose.T_map_base.x, 1e-9);        // the shift along the axis is gone
  EXPECT_NEAR(kept.y, pose.T_map_base.y + 0.2, 1e-9);  // the one across it stays
  EXPECT_NEAR(kept.yaw_rad, pose.T_map_base.yaw_rad + 0.05, 1e-9);
}

TEST(RelocalizerTest, OptionsValidate) {
  EXPECT_TRUE(Validate(RelocalizationOptions{}).has_value());
  RelocalizationOptions bad;
  bad.global_confirmations = 0;
  EXPECT_FALSE(Validate(bad).has_value());
  RelocalizationOptions bad_sonar;
  bad_sonar.sonar_max_contradicted = 1.5;
  EXPECT_FALSE(Validate(bad_sonar).has_value());
}

}  // namespace
}  // namespace floornav::nav
