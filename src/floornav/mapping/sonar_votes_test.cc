#include "floornav/mapping/sonar_votes.h"

#include <gtest/gtest.h>

#include <cmath>

namespace floornav::mapping {
namespace {

// Votes of one sonar at the origin, facing `yaw`, with one reading.
VoteGrid OneReading(double yaw, double range_m, const SonarVoteOptions& options = {}) {
  VoteGrid grid;
  auto stats = IntegrateSonar({{Pose2{0.0, 0.0, yaw}, range_m}}, Pose2{}, options, grid);
  EXPECT_TRUE(stats) << stats.error().message;
  return grid;
}

int VoteAt(const VoteGrid& grid, Point2 p) { return grid.VoteAt(grid.CellAt(p)); }

TEST(SonarVotesTest, TheConeIsFreeUpToTheEchoAndTheEchoArcOccupied) {
  const VoteGrid grid = OneReading(0.0, 2.0);
  EXPECT_GT(VoteAt(grid, {1.0, 0.0}), 0);
  EXPECT_GT(VoteAt(grid, {1.5, 0.15}), 0);  // inside the 0.26 rad cone
  EXPECT_LT(VoteAt(grid, {2.0, 0.0}), 0);
  EXPECT_LT(VoteAt(grid, {2.0 * std::cos(0.1), 2.0 * std::sin(0.1)}), 0);
  EXPECT_EQ(VoteAt(grid, {1.0, 0.4}), 0);   // outside the cone
  EXPECT_EQ(VoteAt(grid, {2.5, 0.0}), 0);   // behind the echo
  EXPECT_EQ(VoteAt(grid, {-0.5, 0.0}), 0);  // behind the sonar
}

TEST(SonarVotesTest, NoEchoIsFreeOnlyUpToTheFreeLimit) {
  const VoteGrid grid = OneReading(kPi / 2, 5.0);
  EXPECT_GT(VoteAt(grid, {0.0, 2.9}), 0);
  EXPECT_EQ(VoteAt(grid, {0.0, 3.2}), 0);
}

TEST(SonarVotesTest, ClearingOnlyVotesNoArcAndStopsShortOfTheEcho) {
  SonarVoteOptions o;
  o.vote_echo = false;
  o.free_gap_m = 0.2;
  const VoteGrid grid = OneReading(0.0, 2.0, o);
  EXPECT_GT(VoteAt(grid, {1.6, 0.0}), 0);
  EXPECT_EQ(VoteAt(grid, {1.85, 0.0}), 0);
  EXPECT_EQ(VoteAt(grid, {2.0, 0.0}), 0);
}

// The cone's cells are found in a box around the cone: every direction gives the same cells
// as a test of the whole neighbourhood.
TEST(SonarVotesTest, EveryDirectionVotesExactlyTheCellsOfItsCone) {
  const SonarVoteOptions o;
  for (double yaw = -3.0; yaw <= 3.2; yaw += 0.37) {
    const VoteGrid grid = OneReading(yaw, 1.5);
    int wrong = 0, voted = 0;
    for (double y = -1.7; y <= 1.7; y += 0.05) {
      for (double x = -1.7; x <= 1.7; x += 0.05) {
        const CellIndex c = grid.CellAt({x, y});
        const Point2 p = grid.CellCenter(c);
        const Point2 local = Pose2{0.0, 0.0, -yaw} * p;
        const double d = Norm(local), angle = std::atan2(local.y, local.x);
        const bool in_cone = std::abs(angle) <= o.beam_width_rad / 2 &&
                             d <= 1.5 + o.arc_thickness_m / 2 + grid.resolution_m() / 2;
        voted += grid.VoteAt(c) != 0;
        wrong += (grid.VoteAt(c) != 0) != in_cone;
      }
    }
    EXPECT_GT(voted, 40) << "yaw " << yaw;
    EXPECT_LE(wrong, 2) << "yaw " << yaw;  // cells exactly on the cone's edge
  }
}

TEST(SonarVotesTest, BadOptionsAndPosesAreRejected) {
  VoteGrid grid;
  SonarVoteOptions o;
  o.free_gap_m = -0.1;
  auto bad_gap = IntegrateSonar({{Pose2{}, 1.0}}, Pose2{}, o, grid);
  ASSERT_FALSE(bad_gap);
  EXPECT_NE(bad_gap.error().message.find("free_gap_m"), std::string::npos);
  auto nan_pose = IntegrateSonar({{Pose2{}, 1.0}}, Pose2{NAN, 0.0, 0.0}, {}, grid);
  ASSERT_FALSE(nan_pose);
  EXPECT_EQ(nan_pose.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(grid.VoteAt(grid.CellAt({0.5, 0.0})), 0);
}

}  // namespace
}  // namespace floornav::mapping
