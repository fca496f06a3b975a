// The ground truth, the map coverage of a place and the survey's frontier choice on the office
// world and on small hand-made grids.
#include "floornav/eval/ground_truth.h"

#include <gtest/gtest.h>

#include <random>

#include "floornav/eval/coverage.h"
#include "floornav/eval/kidnap.h"
#include "floornav/eval/survey.h"
#include "floornav/sim/simulator.h"
#include "floornav/sim/world.h"

namespace floornav::eval {
namespace {

using mapping::CellState;

const GroundTruth& OfficeTruth() {
  static const GroundTruth truth = [] {
    auto t = GroundTruth::Make(sim::MakeOfficeWorld(), nav::NavigatorOptions{}, 0.05);
    EXPECT_TRUE(t.has_value());
    return std::move(*t);
  }();
  return truth;
}

TEST(GroundTruthTest, GoalsOutsideTheWorldOrInAWallAreRefusedWithTheReason) {
  const GroundTruth& truth = OfficeTruth();
  auto outside = truth.CheckGoal({500, 500}, "the goal", std::nullopt);
  ASSERT_FALSE(outside.has_value());
  EXPECT_EQ(outside.error().code, ErrorCode::kGoalBlocked);
  EXPECT_NE(outside.error().message.find("outside the world"), std::string::npos);
  auto wall = truth.CheckGoal({10, 5}, "the goal", std::nullopt);
  ASSERT_FALSE(wall.has_value());
  EXPECT_NE(wall.error().message.find("inside a wall"), std::string::npos);
}

TEST(GroundTruthTest, RandomGoalsAreReachableWithinTheDistancesAndRepeatWithTheSeed) {
  const GroundTruth& truth = OfficeTruth();
  const Point2 start = sim::MakeOfficeWorld().start.translation();
  std::mt19937_64 a(7), b(7);
  for (int i = 0; i < 3; ++i) {
    auto goal = truth.RandomReachable(a, start, 2.0, 12.0);
    ASSERT_TRUE(goal.has_value());
    EXPECT_GE(Distance(*goal, start), 2.0);
    EXPECT_LE(Distance(*goal, start), 12.0);
    EXPECT_TRUE(truth.CheckGoal(*goal, "goal", start).has_value());
    auto again = truth.RandomReachable(b, start, 2.0, 12.0);
    ASSERT_TRUE(again.has_value());
    EXPECT_EQ(goal->x, again->x);
    EXPECT_EQ(goal->y, again->y);
  }
}

TEST(CoverageTest, TheTrueMapKnowsEverythingAnEmptyMapNothing) {
  const GroundTruth& truth = OfficeTruth();
  const Point2 start = sim::MakeOfficeWorld().start.translation();
  const MappedCoverage all = CoverageFrom(truth, truth.grid, start, 3.0);
  EXPECT_EQ(all.rays, 72);
  ASSERT_GT(all.wall_rays, 0);
  EXPECT_DOUBLE_EQ(all.walls, 1.0);
  EXPECT_DOUBLE_EQ(all.free, 1.0);
  const mapping::OccupancyGrid empty(truth.grid.geometry(), CellState::kUnknown);
  const MappedCoverage none = CoverageFrom(truth, empty, start, 3.0);
  EXPECT_EQ(none.wall_rays, all.wall_rays);
  EXPECT_DOUBLE_EQ(none.walls, 0.0);
  EXPECT_DOUBLE_EQ(none.free, 0.0);
}

// A 4 m x 4 m grid, unknown but for a free 2 m square in its middle: the frontier is the
// square's border.
mapping::OccupancyGrid FreeSquareInUnknown() {
  mapping::GridGeometry g{40, 40, 0.1, {0, 0}};
  mapping::OccupancyGrid grid(g, CellState::kUnknown);
  for (int y = 10; y < 30; ++y)
    for (int x = 10; x < 30; ++x) grid.set(x, y, CellState::kFree);
  return grid;
}

TEST(SurveyTest, TheNextTargetIsOnTheFrontierAndNoneWhenTheClusterIsTooSmall) {
  const mapping::OccupancyGrid grid = FreeSquareInUnknown();
  const Point2 centre{2.0, 2.0};
  auto target = NextSurveyTarget(grid, centre, {2.6, 2.0}, 5.0, {}, 3);
  ASSERT_TRUE(target.has_value());
  const mapping::CellIndex c = grid.geometry().CellAt(*target);
  EXPECT_EQ(grid.at(c), CellState::kFree);
  const bool on_border = c.x == 10 || c.x == 29 || c.y == 10 || c.y == 29;
  EXPECT_TRUE(on_border) << target->x << ", " << target->y;
  EXPECT_GT(target->x, 2.0);  // nearer the robot, east of the centre
  EXPECT_FALSE(NextSurveyTarget(grid, centre, centre, 5.0, {}, 1000).has_value());
}

TEST(GroundTruthTest, ReachableFloorCoverageCountsTheFreeFloorTheBuiltMapKnows) {
  const GroundTruth& truth = OfficeTruth();
  const Point2 start = sim::MakeOfficeWorld().start.translation();
  const ReachableFloor floor(truth, start, 0.25);
  // The office is 20 m x 15 m; walls, furniture and the 0.25 m clearance take a share.
  EXPECT_GT(floor.area_m2(), 180.0);
  EXPECT_LT(floor.area_m2(), 300.0);
  // The true map itself: all the floor mapped, every obstacle a true one.
  const ExploredCoverage all = floor.Measure(truth.grid);
  EXPECT_NEAR(all.coverage, 1.0, 1e-9);
  EXPECT_NEAR(all.obstacle_precision, 1.0, 1e-9);
  EXPECT_GT(all.obstacle_cells, 0);
  // An empty map: nothing; a map with one phantom obstacle in the corridor: precision below 1.
  mapping::OccupancyGrid built(truth.grid.geometry());
  EXPECT_EQ(floor.Measure(built).coverage, 0.0);
  for (int y = 0; y < built.height(); ++y)
    for (int x = 0; x < built.width(); ++x)
      if (built.geometry().CellCenter({x, y}).x < 10.0) built.set(x, y, truth.grid.at(x, y));
  built.set(built.geometry().CellAt({5.0, 7.5}), CellState::kOccupied);
  const ExploredCoverage half = floor.Measure(built);
  EXPECT_GT(half.coverage, 0.35);
  EXPECT_LT(half.coverage, 0.65);
  EXPECT_LT(half.obstacle_precision, 1.0);
  EXPECT_GT(half.obstacle_precision, 0.99);
  // A start outside the world has no reachable floor.
  EXPECT_EQ(ReachableFloor(truth, {500.0, 500.0}, 0.25).area_m2(), 0.0);
}

// A random kidnapping spot needs nothing of the built map: with an empty one the demo's choice
// finds no place it knows, the random one finds a clear, reachable place 3 m or more away, the
// same for the same seed, and reports that the map knows none of it.
TEST(GroundTruthTest, ARandomKidnappingSpotIsClearReachableAndIgnoresTheBuiltMap) {
  const GroundTruth& truth = OfficeTruth();
  const sim::World world = sim::MakeOfficeWorld();
  sim::Simulator sim(world, sim::SimulatorOptions{});
  const mapping::OccupancyGrid empty(truth.grid.geometry());
  const Point2 from = world.start.translation();
  std::mt19937_64 rng(7);
  EXPECT_FALSE(PickKidnapPose(rng, truth, empty, from, sim, 3.0).has_value());
  std::mt19937_64 a(7), b(7);
  const auto spot = PickRandomKidnapPose(a, truth, empty, from, sim, 3.0);
  ASSERT_TRUE(spot.has_value());
  const Point2 p = spot->pose.translation();
  EXPECT_GE(Distance(p, from), 3.0);
  EXPECT_TRUE(truth.Free(p));
  EXPECT_FALSE(truth.planner.CSpace().IsBlocked(p));
  EXPECT_FALSE(sim.FootprintCollides(spot->pose));
  EXPECT_TRUE(truth.CheckGoal(p, "spot", from).has_value());
  EXPECT_EQ(spot->coverage.walls, 0.0);
  EXPECT_EQ(spot->coverage.free, 0.0);
  const auto again = PickRandomKidnapPose(b, truth, empty, from, sim, 3.0);
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->pose.x, spot->pose.x);
  EXPECT_EQ(again->pose.y, spot->pose.y);
}

}  // namespace
}  // namespace floornav::eval
