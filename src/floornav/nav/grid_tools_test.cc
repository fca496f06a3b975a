#include "floornav/nav/grid_tools.h"

#include <gtest/gtest.h>

namespace floornav::nav {
namespace {

using mapping::CellState;
using mapping::GridGeometry;
using mapping::OccupancyGrid;

OccupancyGrid Filled(int w, int h, Point2 origin, CellState s, double res = 0.1) {
  return OccupancyGrid(GridGeometry{w, h, res, origin}, s);
}

TEST(ComposePlanningGridTest, LiveCellsOverrideReferenceAndSonarPointsAreOccupied) {
  const OccupancyGrid reference = Filled(20, 20, {0, 0}, CellState::kFree);
  OccupancyGrid live = Filled(5, 5, {1, 1}, CellState::kUnknown);
  live.set(2, 2, CellState::kOccupied);  // centre (1.25, 1.25)
  const OccupancyGrid g = ComposePlanningGrid(&reference, live, {{0.55, 0.55}}, {{5.0, 5.0}}, 1.0);
  EXPECT_EQ(g.StateAt({1.25, 1.25}), CellState::kOccupied);
  EXPECT_EQ(g.StateAt({1.05, 1.05}), CellState::kFree);  // live unknown keeps reference
  EXPECT_EQ(g.StateAt({0.55, 0.55}), CellState::kOccupied);
  EXPECT_EQ(g.StateAt({1.85, 1.85}), CellState::kFree);
  EXPECT_EQ(g.StateAt({3.0, 3.0}), CellState::kUnknown);
  // Padded around the included point.
  EXPECT_GE(g.geometry().origin.x + g.geometry().width_m(), 5.9);
}

TEST(ComposePlanningGridTest, WithoutReferenceCoversLiveAndIncludedPoints) {
  OccupancyGrid live = Filled(10, 10, {0, 0}, CellState::kFree);
  const OccupancyGrid g = ComposePlanningGrid(nullptr, live, {}, {{-3, -3}}, 0.5);
  EXPECT_LE(g.geometry().origin.x, -3.5 + 1e-9);
  EXPECT_EQ(g.StateAt({0.55, 0.55}), CellState::kFree);
  EXPECT_EQ(g.StateAt({-2.0, -2.0}), CellState::kUnknown);
}

TEST(FindFrontiersTest, FindsTheBoundaryBetweenFreeAndUnknown) {
  OccupancyGrid g = Filled(30, 10, {0, 0}, CellState::kUnknown);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 15; ++x)
      g.set(x, y, (x == 0 || y == 0 || y == 9) ? CellState::kOccupied : CellState::kFree);
  // Walls close three sides, so only the x = 1.45 boundary to the unknown remains.
  const auto frontiers = FindFrontiers(g, 3);
  ASSERT_FALSE(frontiers.empty());
  bool found_inner = false;
  for (const Frontier& f : frontiers) {
    EXPECT_EQ(g.StateAt(f.target), CellState::kFree);
    if (std::abs(f.target.x - 1.45) < 0.06) found_inner = true;
  }
  EXPECT_TRUE(found_inner);
}

TEST(FindFrontiersTest, ClosedRoomHasNoFrontiers) {
  OccupancyGrid g = Filled(10, 10, {0, 0}, CellState::kOccupied);
  for (int y = 1; y < 9; ++y)
    for (int x = 1; x < 9; ++x) g.set(x, y, CellState::kFree);
  EXPECT_TRUE(FindFrontiers(g, 1).empty());
}

TEST(CompareMapsTest, PerfectMapScoresOneAndEmptyMapScoresZeroCoverage) {
  OccupancyGrid truth = Filled(10, 10, {0, 0}, CellState::kFree);
  truth.set(5, 5, CellState::kOccupied);
  const MapAccuracy same = CompareMaps(truth, truth);
  EXPECT_DOUBLE_EQ(same.agreement, 1.0);
  EXPECT_DOUBLE_EQ(same.free_coverage, 1.0);
  const MapAccuracy empty = CompareMaps(Filled(10, 10, {0, 0}, CellState::kUnknown), truth);
  EXPECT_EQ(empty.known_cells, 0);
  EXPECT_DOUBLE_EQ(empty.free_coverage, 0.0);
}

// A 6 m x 3 m room split by a wall at x = 3 m (0.1 m cells): strong evidence everywhere but
// for a 1.4 m stretch of weak evidence (a door a person was seen in).
struct SplitRoom {
  GridGeometry g{60, 30, 0.1, {0, 0}};
  std::vector<std::uint8_t> evidence = std::vector<std::uint8_t>(60 * 30, 0);
  void Wall(int strength, int y0, int y1) {
    for (int y = y0; y < y1; ++y) evidence[static_cast<std::size_t>(y) * 60 + 30] = strength;
  }
};

TEST(WeakestBarrierTest, ForgetsOnlyTheWeakStretchOfTheWall) {
  SplitRoom room;
  room.Wall(8, 0, 30);
  room.Wall(2, 8, 22);
  const auto cells = WeakestBarrier(room.g, room.evidence, {1.0, 1.0}, {5.0, 1.0}, 0.3);
  ASSERT_FALSE(cells.empty());
  for (const auto& c : cells) {
    EXPECT_EQ(c.x, 30);
    EXPECT_GE(c.y, 8);
    EXPECT_LT(c.y, 22);
  }
}

TEST(WeakestBarrierTest, NeverForgetsMarkedObstaclesOrWhatStandsByTheStart) {
  SplitRoom room;
  room.Wall(255, 0, 30);
  EXPECT_TRUE(WeakestBarrier(room.g, room.evidence, {1.0, 1.0}, {5.0, 1.0}, 0.3).empty());
  // A uniform wall: the robot right next to it gets nothing within its reach forgotten, but
  // the goal still gets a way through, farther along the wall.
  room.Wall(8, 0, 30);
  const auto cells = WeakestBarrier(room.g, room.evidence, {2.8, 1.5}, {5.0, 1.5}, 0.3);
  ASSERT_FALSE(cells.empty());
  for (const auto& c : cells) EXPECT_GE(Distance(room.g.CellCenter(c), {2.8, 1.5}), 0.4 - 1e-9);
  // Start or goal off the grid.
  EXPECT_TRUE(WeakestBarrier(room.g, room.evidence, {-1.0, 1.0}, {5.0, 1.0}, 0.3).empty());
}

}  // namespace
}  // namespace floornav::nav
