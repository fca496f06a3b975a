#include "floornav/nav/live_map.h"

#include <gtest/gtest.h>

#include <cmath>

#include "floornav/mapping/testing/synthetic_camera.h"

namespace floornav::nav {
namespace {

using mapping::CellState;

Timestamp At(double s) { return Timestamp{FromSeconds(s)}; }

// A pipeline (masks given, no segmentation) whose one sonar looks along +x from the axle and
// votes with `sonar` (nullopt: the sonar does not vote).
mapping::FramePipeline OneSonarPipeline(std::optional<mapping::SonarVoteOptions> sonar) {
  mapping::FramePipelineSetup setup;
  setup.camera = mapping::testing::MakePinholeFloorCamera();
  setup.sonar = std::move(sonar);
  setup.sonar_poses = {Pose2{}};
  return mapping::FramePipeline(std::move(setup));
}

// A live map (SeeWall votes echoes into it as obstacles).
LiveMap SonarMap(const ReplanOptions& replan = {}) {
  return LiveMap(mapping::VoteGridOptions{}, replan);
}

// Votes an echo `range_m` ahead of `from` often enough to be an obstacle.
void SeeWall(LiveMap& map, const Pose2& from, double range_m) {
  const mapping::FramePipeline pipeline = OneSonarPipeline(mapping::SonarVoteOptions{});
  for (int i = 0; i < 6; ++i) ASSERT_TRUE(map.IntegrateSonar(pipeline, {range_m}, from));
}

TEST(LiveMapTest, WithoutSonarVotesTheSonarLeavesTheMapAlone) {
  LiveMap map(mapping::VoteGridOptions{}, ReplanOptions{});
  EXPECT_FALSE(map.IntegrateSonar(OneSonarPipeline(std::nullopt), {1.0}, Pose2{}));
  EXPECT_EQ(map.votes().KnownBounds().max_x, map.votes().KnownBounds().min_x);
}

TEST(LiveMapTest, MarksArePlannedAsObstaclesUntilTheirLifetimeEnds) {
  ReplanOptions replan;
  replan.sonar_obstacle_lifetime_s = 5.0;
  LiveMap map = SonarMap(replan);
  map.Mark({{1.0, 0.0}}, Pose2{2.0, 0.0, 0.0}, At(0));
  const mapping::OccupancyGrid now = map.ComposePlanning(nullptr, {{0.0, 0.0}}, At(1));
  EXPECT_EQ(now.StateAt(Point2{3.0, 0.0}), CellState::kOccupied);
  std::vector<Point2> near;
  map.AppendObstaclesNear(Pose2{2.0, 0.0, 0.0}, 1.5, near);
  ASSERT_EQ(near.size(), 1u);
  EXPECT_NEAR(near[0].x, 1.0, 1e-9);
  const mapping::OccupancyGrid later = map.ComposePlanning(nullptr, {{0.0, 0.0}}, At(5));
  EXPECT_NE(later.StateAt(Point2{3.0, 0.0}), CellState::kOccupied);
}

TEST(LiveMapTest, TheExplorersGridHoldsTheLiveMarksOnTheLiveMap) {
  ReplanOptions replan;
  replan.sonar_obstacle_lifetime_s = 5.0;
  LiveMap map = SonarMap(replan);
  SeeWall(map, Pose2{}, 4.0);  // free floor along +x, a wall at 4 m
  map.Mark({{1.0, 0.0}}, Pose2{1.0, 0.0, 0.0}, At(0));
  const mapping::OccupancyGrid marked = map.WithMarks(At(1));
  EXPECT_EQ(marked.StateAt(Point2{2.0, 0.0}), CellState::kOccupied);
  EXPECT_EQ(marked.StateAt(Point2{4.0, 0.0}), CellState::kOccupied);
  EXPECT_EQ(map.votes().ToOccupancyGrid().StateAt(Point2{2.0, 0.0}), CellState::kFree);
  // Nothing padded: the grid is the live map's.
  EXPECT_EQ(marked.geometry().width, map.votes().ToOccupancyGrid().geometry().width);
  const mapping::OccupancyGrid later = map.WithMarks(At(5));
  EXPECT_EQ(later.StateAt(Point2{2.0, 0.0}), CellState::kFree);
}

TEST(LiveMapTest, ForgettingKeepsWhatStandsNearTheRobot) {
  LiveMap map = SonarMap();
  SeeWall(map, Pose2{}, 1.0);
  SeeWall(map, Pose2{}, 3.0);
  ASSERT_EQ(map.votes().StateAt(Point2{1.0, 0.0}), CellState::kOccupied);
  ASSERT_EQ(map.votes().StateAt(Point2{3.0, 0.0}), CellState::kOccupied);
  const int min_vote = mapping::VoteGridOptions{}.min_vote;
  EXPECT_GT(map.ForgetObstacles(kForgetAllBeyondM, min_vote - 1, {0.0, 0.0}, nullptr), 0);
  EXPECT_EQ(map.votes().StateAt(Point2{1.0, 0.0}), CellState::kOccupied);
  EXPECT_EQ(map.votes().StateAt(Point2{3.0, 0.0}), CellState::kUnknown);
}

TEST(LiveMapTest, WithAReferenceMapOnlyObstaclesOnItsFreeFloorAreForgotten) {
  LiveMap map = SonarMap();
  SeeWall(map, Pose2{}, 3.0);
  mapping::OccupancyGrid reference(mapping::GridGeometry{100, 100, 0.05, {-2.5, -2.5}},
                                   CellState::kOccupied);
  EXPECT_EQ(map.ForgetObstacles(1.0, -100, {0.0, 0.0}, &reference), 0);
  EXPECT_EQ(map.votes().StateAt(Point2{3.0, 0.0}), CellState::kOccupied);
}

TEST(LiveMapTest, TheWeakestBarrierBetweenRobotAndGoalIsForgottenOncePerGoal) {
  LiveMap map = SonarMap();
  // A closed reference box from (-1, -1) to (4, 1), and a live wall across it at x = 1.5.
  mapping::OccupancyGrid reference(mapping::GridGeometry{100, 40, 0.05, {-1.0, -1.0}});
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 100; ++x) {
      const bool wall = x == 0 || y == 0 || x == 99 || y == 39;
      reference.set(x, y, wall ? CellState::kOccupied : CellState::kFree);
    }
  const auto see_wall = [&] {
    for (double y = -0.9; y <= 0.9; y += 0.05) SeeWall(map, Pose2{0.0, y, 0.0}, 1.5);
  };
  see_wall();
  const Point2 robot{0.0, 0.0}, goal{3.0, 0.0};
  EXPECT_GT(map.ForgetWeakestBarrier(robot, goal, &reference, 0.33, At(0)), 0);
  // Seen again: this goal does not forget those cells a second time.
  see_wall();
  EXPECT_EQ(map.ForgetWeakestBarrier(robot, goal, &reference, 0.33, At(1)), 0);
  map.NewGoal();
  EXPECT_GT(map.ForgetWeakestBarrier(robot, goal, &reference, 0.33, At(2)), 0);
}

TEST(LiveMapTest, ClearForgetsVotesAndMarks) {
  LiveMap map = SonarMap();
  SeeWall(map, Pose2{}, 1.0);
  map.Mark({{0.5, 0.0}}, Pose2{}, At(0));
  map.Clear();
  std::vector<Point2> near;
  map.AppendObstaclesNear(Pose2{}, 2.0, near);
  EXPECT_TRUE(near.empty());
}

}  // namespace
}  // namespace floornav::nav
