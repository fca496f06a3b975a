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

TEST(RelocalizerTest, OptionsValidate) {
  EXPECT_TRUE(Validate(RelocalizationOptions{}).has_value());
  RelocalizationOptions bad;
  bad.global_confirmations = 0;
  EXPECT_FALSE(Validate(bad).has_value());
}

}  // namespace
}  // namespace floornav::nav
