#include "floornav/planning/moving_ai.h"

#include <gtest/gtest.h>

#include "floornav/core/testing/test_support.h"
#include "floornav/planning/map_loading.h"

namespace floornav::planning {
namespace {

using mapping::CellState;

TEST(MovingAiTest, MapRowsAreFlippedSoRowZeroIsTheBottom) {
  auto grid = ParseMovingAiMap("type octile\nheight 2\nwidth 3\nmap\n.@T\nGS.\n", "t.map");
  ASSERT_TRUE(grid) << grid.error().ToString();
  EXPECT_EQ(grid->width(), 3);
  EXPECT_EQ(grid->height(), 2);
  EXPECT_EQ(grid->resolution_m(), 1.0);
  // File row 0 (top) ".@T" is grid row 1.
  EXPECT_EQ(grid->at(0, 1), CellState::kFree);
  EXPECT_EQ(grid->at(1, 1), CellState::kOccupied);
  EXPECT_EQ(grid->at(2, 1), CellState::kOccupied);
  EXPECT_EQ(grid->at(0, 0), CellState::kFree);  // G
  EXPECT_EQ(grid->at(1, 0), CellState::kFree);  // S
}

TEST(MovingAiTest, QueryCornerIsTheTopLeftCornerOfItsCell) {
  // Cell (x, y) of the file spans grid x in [x, x+1], grid y in [h-1-y, h-y]: its top-left
  // corner is (x, h - y).
  EXPECT_EQ(MovingAiCornerToMap(2, 0, 5), (Point2{2, 5}));
  EXPECT_EQ(MovingAiCornerToMap(0, 5, 5), (Point2{0, 0}));
  EXPECT_EQ(MapToMovingAiCorner(MovingAiCornerToMap(3, 1, 7), 7), (Point2{3, 1}));
}

TEST(MovingAiTest, MalformedMapsNameTheFileAndLine) {
  auto bad_width = ParseMovingAiMap("type octile\nheight 2\nwidth x\nmap\n..\n..\n", "a.map");
  ASSERT_FALSE(bad_width);
  EXPECT_EQ(bad_width.error().code, ErrorCode::kParse);
  EXPECT_NE(bad_width.error().message.find("a.map:3"), std::string::npos);
  auto short_rows = ParseMovingAiMap("type octile\nheight 3\nwidth 2\nmap\n..\n.\n", "b.map");
  ASSERT_FALSE(short_rows);
  EXPECT_NE(short_rows.error().message.find("b.map"), std::string::npos);
  auto not_a_map = ParseMovingAiMap("P5\n10 10\n255\n", "c.map");
  ASSERT_FALSE(not_a_map);
  EXPECT_EQ(not_a_map.error().code, ErrorCode::kParse);
  auto missing = LoadMovingAiMap("/nonexistent/x.map");
  ASSERT_FALSE(missing);
}

TEST(MovingAiTest, ScenariosParseAndRejectGarbage) {
  auto q = ParseMovingAiScenarios("version 1\n0\tmaps/a.map\t4\t4\t1\t2\t3\t0\t2.5\n", "s.scen");
  ASSERT_TRUE(q) << q.error().ToString();
  ASSERT_EQ(q->size(), 1u);
  EXPECT_EQ((*q)[0].start_x, 1);
  EXPECT_EQ((*q)[0].start_y, 2);
  EXPECT_EQ((*q)[0].goal_x, 3);
  EXPECT_EQ((*q)[0].goal_y, 0);
  EXPECT_DOUBLE_EQ((*q)[0].reference_length, 2.5);
  auto bad =
      ParseMovingAiScenarios("version 1\n0\tmaps/a.map\t4\t4\tone\t2\t3\t0\t2.5\n", "s.scen");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("s.scen:2"), std::string::npos);
  auto outside = ParseMovingAiScenarios("0\tmaps/a.map\t4\t4\t9\t2\t3\t0\t2.5\n", "o.scen");
  ASSERT_FALSE(outside);
}

TEST(MovingAiTest, RealBenchmarkFilesLoad) {
  FLOORNAV_REQUIRE_DATA("planning/maps/dao/arena.map");
  auto map = LoadPlanningMap(floornav::testing::DataPath("planning/maps/dao/arena.map").string());
  ASSERT_TRUE(map) << map.error().ToString();
  EXPECT_EQ(map->format, MapFormat::kMovingAi);
  EXPECT_EQ(map->grid.width(), 49);
  auto scen = LoadMovingAiScenarios(
      floornav::testing::DataPath("planning/scenarios/dao/arena.map.scen").string());
  ASSERT_TRUE(scen);
  EXPECT_GT(scen->size(), 100u);
  auto unknown = LoadPlanningMap("map.png");
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().code, ErrorCode::kUnsupported);
}

}  // namespace
}  // namespace floornav::planning
