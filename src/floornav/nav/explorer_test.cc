#include "floornav/nav/explorer.h"

#include <gtest/gtest.h>

namespace floornav::nav {
namespace {

using mapping::CellState;

Timestamp At(double s) { return Timestamp{FromSeconds(s)}; }

// A 4 m x 2 m free room at 0.05 m cells, unknown around it, every wall mapped but the right
// one: one frontier, along the right edge.
mapping::OccupancyGrid Room() {
  mapping::GridGeometry g{100, 60, 0.05, {-0.5, -0.5}};
  mapping::OccupancyGrid grid(g);
  for (int y = 10; y < 50; ++y)
    for (int x = 10; x < 90; ++x)
      grid.set(x, y, x == 10 || y == 10 || y == 49 ? CellState::kOccupied : CellState::kFree);
  return grid;
}

planning::CSpaceGrid NothingBlocked(const mapping::OccupancyGrid& grid) {
  planning::CSpaceGrid c;
  c.geometry = grid.geometry();
  c.blocked = cv::Mat::zeros(c.geometry.height, c.geometry.width, CV_8UC1);
  return c;
}

TEST(ExplorerTest, RanksFrontiersCheapestFirstAndSkipsVisitedOnes) {
  ExploreOptions o;
  Explorer e(o);
  e.Start(false, At(0));
  const mapping::OccupancyGrid grid = Room();
  const Point2 robot{3.5, 1.0};  // near the right edge
  const std::vector<FrontierTarget> ranked = e.RankFrontiers(grid, NothingBlocked(grid), robot);
  ASSERT_FALSE(ranked.empty());
  for (std::size_t i = 1; i < ranked.size(); ++i) EXPECT_LE(ranked[i - 1].cost, ranked[i].cost);
  EXPECT_GT(ranked.front().target.x, 3.9);  // on the right edge
  e.MarkVisited(ranked.front().target);
  const std::vector<FrontierTarget> again = e.RankFrontiers(grid, NothingBlocked(grid), robot);
  EXPECT_EQ(again.size() + 1, ranked.size());
}

TEST(ExplorerTest, AFrontierTheRobotCannotStandInIsNotATarget) {
  Explorer e{ExploreOptions{}};
  const mapping::OccupancyGrid grid = Room();
  planning::CSpaceGrid all = NothingBlocked(grid);
  all.blocked.setTo(1);
  EXPECT_TRUE(e.RankFrontiers(grid, all, {1.0, 1.0}).empty());
}

TEST(ExplorerTest, ATargetIsStaleOnceNoUnknownCellIsNextToIt) {
  mapping::VoteGrid live;
  const Point2 p{0.0, 0.0};
  for (int i = 0; i < 5; ++i) live.VoteFree(live.CellAt(p));
  EXPECT_FALSE(Explorer::TargetStale(live, p, 0.05));  // unknown all around
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx)
      for (int i = 0; i < 5; ++i) live.VoteFree(live.CellAt(p + Point2{dx * 0.05, dy * 0.05}));
  EXPECT_TRUE(Explorer::TargetStale(live, p, 0.05));
}

TEST(ExplorerTest, TheTimeLimitAndTheRecheckPeriodCountFromTheStart) {
  ExploreOptions o;
  o.max_time_s = 10.0;
  Explorer e(o);
  e.Start(false, At(5));
  EXPECT_FALSE(e.TimeUp(At(15)));
  EXPECT_TRUE(e.TimeUp(At(15.1)));
  e.NoteCheck(At(5));
  EXPECT_FALSE(e.CheckDue(At(5) + FromSeconds(o.target_check_period_s / 2)));
  EXPECT_TRUE(e.CheckDue(At(5) + FromSeconds(o.target_check_period_s)));
}

TEST(ExplorerTest, ThePaperGoalLiesAheadUnlessGiven) {
  ExploreOptions o;
  Explorer e(o);
  const Point2 ahead = e.PaperGoal(Pose2{1.0, 2.0, kPi / 2}, std::nullopt);
  EXPECT_NEAR(ahead.x, 1.0, 1e-9);
  EXPECT_NEAR(ahead.y, 2.0 + o.paper_goal_distance_m, 1e-9);
  const Point2 given = e.PaperGoal(Pose2{}, Point2{7.0, 8.0});
  EXPECT_EQ(given.x, 7.0);
}

}  // namespace
}  // namespace floornav::nav
