#include "floornav/sim/world.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include "floornav/core/testing/test_support.h"
#include "floornav/mapping/map_io.h"
#include "floornav/sim/simulator.h"

namespace floornav::sim {
namespace {

using mapping::CellState;
using ::testing::HasSubstr;

TEST(WorldTest, OfficeIsBuiltInAndHasRoomsGoalsAndAPerson) {
  auto w = LoadWorld("office");
  ASSERT_TRUE(w.has_value()) << w.error().ToString();
  EXPECT_EQ(w->name, "office");
  EXPECT_GE(w->goals.size(), 4u);
  EXPECT_EQ(w->people.size(), 1u);
  EXPECT_FALSE(w->tables.empty());
  EXPECT_FALSE(w->cylinders.empty());
  EXPECT_NEAR(w->bounds_max.x - w->bounds_min.x, 22.0, 1e-9);
  EXPECT_TRUE(w->FindGoal("room_ne").has_value());
  EXPECT_FALSE(w->FindGoal("kitchen").has_value());
}

TEST(WorldTest, RasterizedOfficeHasWallsFreeCorridorAndDoors) {
  const World w = MakeOfficeWorld();
  const mapping::OccupancyGrid g = RasterizeWorld(w, 0.05);
  EXPECT_EQ(g.StateAt({0.0, 3.0}), CellState::kOccupied);  // outer wall
  EXPECT_EQ(g.StateAt({7.0, 6.5}), CellState::kOccupied);  // corridor wall
  EXPECT_EQ(g.StateAt({4.45, 6.5}), CellState::kFree);     // door centre
  EXPECT_EQ(g.StateAt({8.0, 7.5}), CellState::kFree);      // corridor
  EXPECT_EQ(g.StateAt(w.start.translation()), CellState::kFree);
  EXPECT_EQ(g.StateAt({15.0, 3.5}), CellState::kOccupied);  // pillar
  // The table's top is not an obstacle on the floor, its legs are.
  const Table& t = w.tables[0];
  EXPECT_EQ(g.StateAt(t.pose.translation()), CellState::kFree);
  const Point2 leg =
      t.pose * Point2{t.size_x_m / 2 - t.leg_inset_m, t.size_y_m / 2 - t.leg_inset_m};
  EXPECT_EQ(g.StateAt(leg), CellState::kOccupied);
}

TEST(WorldTest, WorldYamlRoundTripsThroughItsOwnDump) {
  const World office = MakeOfficeWorld();
  auto w = ParseWorldYaml(WorldToYaml(office), "office.yaml");
  ASSERT_TRUE(w.has_value()) << w.error().ToString();
  EXPECT_EQ(w->walls.size(), office.walls.size());
  EXPECT_EQ(w->boxes.size(), office.boxes.size());
  EXPECT_EQ(w->goals[1].name, office.goals[1].name);
  EXPECT_EQ(w->walls[2].points[1], office.walls[2].points[1]);
}

TEST(WorldTest, SmallWorldYamlGetsDefaultsAndBounds) {
  auto w = ParseWorldYaml(
      "walls:\n  - points: [[0, 0], [4, 0], [4, 3], [0, 3], [0, 0]]\n"
      "floor: {texture: tiles, texture_scale_m: 0.4}\n"
      "goals: [{name: far, position: [3, 2]}]\n",
      "room.yaml");
  ASSERT_TRUE(w.has_value()) << w.error().ToString();
  EXPECT_EQ(w->floor.texture, "tiles");
  EXPECT_LT(w->bounds_min.x, -0.9);
  EXPECT_GT(w->bounds_max.x, 4.9);
  EXPECT_DOUBLE_EQ(w->walls[0].height_m, 2.5);
}

struct BadCase {
  const char* text;
  const char* expect_key;
  const char* expect_message;
};

TEST(WorldTest, MalformedWorldFilesNameFileLineAndKey) {
  const BadCase cases[] = {
      {"walls:\n  - points: [[0, 0], [1, 0]]\n    hieght_m: 2\n", "walls[0].hieght_m",
       "unknown key"},
      {"boxes:\n  - pose: [1, 2, 0]\n    size_x_m: wide\n", "boxes[0].size_x_m",
       "expected a number"},
      {"cylinders:\n  - center: [1, 2]\n    radius_m: .nan\n", "cylinders[0].radius_m", "finite"},
      {"floor: {texture: marble}\n", "floor", "marble"},
      {"walls:\n  - points: [[0, 0]]\n", "walls[0]", ">= 2"},
      {"people:\n  - waypoints: [[0, 0]]\n    radius_m: -1\n", "people[0]", "radius_m"},
  };
  floornav::testing::TempDir dir;
  for (const auto& c : cases) {
    const std::string path = dir.File("bad.yaml");
    std::ofstream(path) << c.text;
    auto w = LoadWorld(path);
    ASSERT_FALSE(w.has_value()) << c.text;
    EXPECT_EQ(w.error().code, ErrorCode::kConfig) << w.error().ToString();
    EXPECT_THAT(w.error().message, HasSubstr("bad.yaml:")) << c.text;
    EXPECT_THAT(w.error().message, HasSubstr(c.expect_key)) << w.error().message;
    EXPECT_THAT(w.error().message, HasSubstr(c.expect_message)) << w.error().message;
  }
}

TEST(WorldTest, MissingFilesAreNotFound) {
  auto w = LoadWorld("no/such/world.yaml");
  ASSERT_FALSE(w.has_value());
  EXPECT_EQ(w.error().code, ErrorCode::kNotFound);
  EXPECT_THAT(w.error().message, HasSubstr("no/such/world.yaml"));
  floornav::testing::TempDir dir;
  std::ofstream(dir.File("map.yaml"))
      << "image: missing.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n";
  auto m = LoadWorld(dir.File("map.yaml"));
  ASSERT_FALSE(m.has_value());
  EXPECT_THAT(m.error().message, HasSubstr("missing.pgm"));
}

TEST(WorldTest, RosMapWithOriginYawIsRefused) {
  floornav::testing::TempDir dir;
  mapping::GridGeometry geo{.width = 20, .height = 10, .resolution_m = 0.1, .origin = {0, 0}};
  ASSERT_TRUE(
      mapping::SaveRosMap(mapping::OccupancyGrid(geo, CellState::kFree), dir.File("m.yaml")));
  std::ofstream(dir.File("r.yaml")) << "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0.5]\n"
                                       "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
  auto w = LoadWorld(dir.File("r.yaml"));
  ASSERT_FALSE(w.has_value());
  EXPECT_EQ(w.error().code, ErrorCode::kUnsupported);
}

TEST(WorldTest, RosMapBecomesWallsHonouringOriginAndResolution) {
  FLOORNAV_REQUIRE_DATA("maps/nav2_turtlebot3_world/turtlebot3_world.yaml");
  const std::string yaml =
      floornav::testing::DataPath("maps/nav2_turtlebot3_world/turtlebot3_world.yaml").string();
  auto map = mapping::LoadRosMap(yaml);
  ASSERT_TRUE(map.has_value());
  auto w = LoadWorld(yaml);
  ASSERT_TRUE(w.has_value()) << w.error().ToString();
  ASSERT_TRUE(w->grid_walls.has_value());
  EXPECT_DOUBLE_EQ(w->bounds_min.x, -10.0);
  // Ground truth of the world = the map's occupied cells.
  const mapping::OccupancyGrid g = RasterizeWorld(*w, map->resolution_m());
  int occupied = 0, agree = 0;
  for (int y = 0; y < map->height(); ++y) {
    for (int x = 0; x < map->width(); ++x) {
      if (map->at(x, y) != CellState::kOccupied) continue;
      ++occupied;
      if (g.StateAt(map->geometry().CellCenter({x, y})) == CellState::kOccupied) ++agree;
    }
  }
  ASSERT_GT(occupied, 100);
  EXPECT_EQ(agree, occupied);
  // The chosen start is free and well away from walls.
  EXPECT_EQ(map->StateAt(w->start.translation()), CellState::kFree);
  for (double dx : {-0.3, 0.3})
    for (double dy : {-0.3, 0.3})
      EXPECT_NE(map->StateAt(w->start.translation() + Point2{dx, dy}), CellState::kOccupied);
}

TEST(WorldTest, WillowGarageMapLoadsAsWorld) {
  FLOORNAV_REQUIRE_DATA("maps/willow_garage/willow-full-0.05.yaml");
  RosMapWorldOptions opt;
  opt.wall_height_m = 1.5;
  auto w = LoadWorld(
      floornav::testing::DataPath("maps/willow_garage/willow-full-0.05.yaml").string(), opt);
  ASSERT_TRUE(w.has_value()) << w.error().ToString();
  EXPECT_DOUBLE_EQ(w->grid_walls->height_m, 1.5);
  EXPECT_GT(w->bounds_max.x - w->bounds_min.x, 20.0);
}

// A 6 m x 3 m map: its west half free (touching the image's edge), its east half unknown.
mapping::OccupancyGrid HalfUnknownMap() {
  mapping::GridGeometry geo{.width = 60, .height = 30, .resolution_m = 0.1, .origin = {0, 0}};
  mapping::OccupancyGrid grid(geo, CellState::kUnknown);
  for (int y = 0; y < geo.height; ++y)
    for (int x = 0; x < geo.width / 2; ++x) grid.set(x, y, CellState::kFree);
  return grid;
}

TEST(WorldTest, RosMapUnknownSpaceAndTheOutsideAreSolidByDefault) {
  const World w = WorldFromGrid(HalfUnknownMap(), RosMapWorldOptions{}, "half");
  ASSERT_TRUE(w.grid_walls->solid_unknown);
  // The truth: unknown cells are obstacles, free cells floor.
  const mapping::OccupancyGrid truth = RasterizeWorld(w, 0.1);
  EXPECT_EQ(truth.StateAt({1.5, 1.5}), CellState::kFree);
  EXPECT_EQ(truth.StateAt({2.95, 1.5}), CellState::kFree);
  EXPECT_EQ(truth.StateAt({3.05, 1.5}), CellState::kOccupied);
  EXPECT_EQ(truth.StateAt({5.5, 2.5}), CellState::kOccupied);
  // The simulator: the robot cannot stand in the void nor across the image's edge, and the
  // sonar meets it.
  Simulator sim(w, SimulatorOptions{});
  EXPECT_FALSE(sim.FootprintCollides({1.5, 1.5, 0}));
  EXPECT_TRUE(sim.FootprintCollides({3.1, 1.5, 0}));
  EXPECT_TRUE(sim.FootprintCollides({0.1, 1.5, 0}));
  EXPECT_TRUE(sim.FootprintCollides({1.5, 2.95, 0}));
  const std::vector<double> ranges = sim.TrueSonarRanges({2.0, 1.5, 0});
  EXPECT_LT(*std::min_element(ranges.begin(), ranges.end()), 1.5);
}

TEST(WorldTest, RosMapUnknownSpaceIsFloorWhenAsked) {
  RosMapWorldOptions options;
  options.solid_unknown = false;
  const World w = WorldFromGrid(HalfUnknownMap(), options, "half");
  const mapping::OccupancyGrid truth = RasterizeWorld(w, 0.1);
  EXPECT_EQ(truth.StateAt({3.05, 1.5}), CellState::kFree);
  Simulator sim(w, SimulatorOptions{});
  EXPECT_FALSE(sim.FootprintCollides({3.1, 1.5, 0}));
  EXPECT_FALSE(sim.FootprintCollides({0.1, 1.5, 0}));
  for (double r : sim.TrueSonarRanges({2.0, 1.5, 0})) EXPECT_GT(r, 1.5);
}

}  // namespace
}  // namespace floornav::sim
