#include "floornav/mapping/map_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "floornav/core/testing/test_support.h"

namespace floornav::mapping {
namespace {

using ::testing::HasSubstr;

TEST(MapIoTest, SaveThenLoadRoundTripsCellsAndGeometry) {
  testing::TempDir dir;
  OccupancyGrid grid(GridGeometry{7, 5, 0.1, {-1.5, 2.0}});
  grid.set(0, 0, CellState::kOccupied);  // bottom-left
  grid.set(6, 4, CellState::kFree);      // top-right
  grid.set(3, 2, CellState::kFree);
  ASSERT_TRUE(SaveRosMap(grid, dir.File("m.yaml")));
  auto back = LoadRosMap(dir.File("m.yaml"));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->width(), 7);
  EXPECT_EQ(back->height(), 5);
  EXPECT_DOUBLE_EQ(back->resolution_m(), 0.1);
  EXPECT_DOUBLE_EQ(back->geometry().origin.x, -1.5);
  EXPECT_EQ(back->cells(), grid.cells());
}

TEST(MapIoTest, LoadsTheRealWillowGarageMap) {
  FLOORNAV_REQUIRE_DATA("maps/willow_garage/willow-full-0.05.yaml");
  auto grid = LoadRosMap(testing::DataPath("maps/willow_garage/willow-full-0.05.yaml").string());
  ASSERT_TRUE(grid) << grid.error().message;
  EXPECT_GT(grid->width(), 1000);
  EXPECT_GT(grid->height(), 800);
  std::size_t occupied = 0, free = 0;
  for (auto c : grid->cells()) {
    occupied += c == CellState::kOccupied;
    free += c == CellState::kFree;
  }
  EXPECT_GT(occupied, 1000u);
  EXPECT_GT(free, 100000u);
}

TEST(MapIoTest, NonZeroOriginYawIsRefused) {
  testing::TempDir dir;
  OccupancyGrid grid(GridGeometry{2, 2, 0.05, {0, 0}});
  ASSERT_TRUE(SaveRosMap(grid, dir.File("m.yaml")));
  std::ofstream(dir.File("m.yaml")) << "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0.3]\n";
  auto back = LoadRosMap(dir.File("m.yaml"));
  ASSERT_FALSE(back);
  EXPECT_EQ(back.error().code, ErrorCode::kUnsupported);
}

TEST(MapIoTest, MissingImageAndBadResolutionGiveClearErrors) {
  testing::TempDir dir;
  std::ofstream(dir.File("a.yaml")) << "image: none.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n";
  auto missing = LoadRosMap(dir.File("a.yaml"));
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  std::ofstream(dir.File("b.yaml")) << "image: none.pgm\nresolution: -1\norigin: [0, 0, 0]\n";
  auto negative = LoadRosMap(dir.File("b.yaml"));
  ASSERT_FALSE(negative);
  EXPECT_THAT(negative.error().message, HasSubstr("resolution"));
  std::ofstream(dir.File("c.yaml")) << "image: none.pgm\nresolution: .nan\norigin: [0, 0, 0]\n";
  EXPECT_FALSE(LoadRosMap(dir.File("c.yaml")));
}

}  // namespace
}  // namespace floornav::mapping
