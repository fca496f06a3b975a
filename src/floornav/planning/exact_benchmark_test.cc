// Exact mode on the Moving AI benchmarks: every query of every provided .scen file (every 4th on
// the one-cell maze unless FLOORNAV_ALL_QUERIES is set; every 25th under sanitizers) against the
// optimal any-angle lengths and the octile lengths.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "floornav/core/testing/test_support.h"
#include "floornav/planning/moving_ai.h"
#include "floornav/planning/planner.h"
#include "floornav/planning/testing_reference.h"

namespace floornav::planning {
namespace {

std::set<std::pair<std::string, int>> OctileExceptions() {
  std::set<std::pair<std::string, int>> out;
  std::ifstream in(floornav::testing::DataPath("planning/octile-exceptions.tsv"));
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string scen;
    int index = -1;
    if (words >> scen >> index) out.insert({scen, index});
  }
  return out;
}

class ExactBenchmarkTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ExactBenchmarkTest, MatchesAnyAngleOptimumAndNeverExceedsOctile) {
  const std::string name = GetParam();  // "dao/arena"
  FLOORNAV_REQUIRE_DATA("planning/maps/" + name + ".map");
  auto grid = LoadMovingAiMap(floornav::testing::DataPath("planning/maps/" + name + ".map"));
  ASSERT_TRUE(grid) << grid.error().ToString();
  auto anyangle =
      LoadMovingAiScenarios(floornav::testing::DataPath("planning/anyangle/" + name + ".map.scen"));
  auto octile = LoadMovingAiScenarios(
      floornav::testing::DataPath("planning/scenarios/" + name + ".map.scen"));
  ASSERT_TRUE(anyangle) << anyangle.error().ToString();
  ASSERT_TRUE(octile) << octile.error().ToString();
  ASSERT_EQ(anyangle->size(), octile->size());
  const auto exceptions = OctileExceptions();
  const bool sanitized = std::getenv("FLOORNAV_SANITIZED") != nullptr;
  std::size_t step = sanitized ? 25 : 1;
  // The one-cell maze (49k corners, every path winding through thousands of them) takes about
  // 45 s for all its 11,960 queries: every 4th query there (all with FLOORNAV_ALL_QUERIES set).
  if (name == "mazes/maze512-1-0" && std::getenv("FLOORNAV_ALL_QUERIES") == nullptr) step *= 4;

  PlannerOptions options;
  options.exact = true;
  // Maps with thousands of corners and winding paths: the whole graph plus ALT landmarks.
  if (name.rfind("mazes/", 0) == 0 || name == "rooms/8room_000" || name == "rooms/16room_000") {
    options.landmarks = 16;
  }
  VisibilityPlanner planner(options);
  ASSERT_TRUE(planner.SetMap(*grid));
  const int h = grid->height();
  auto blocked = [&](int x, int y) {
    return x < 0 || y < 0 || x >= grid->width() || y >= h ||
           grid->at(x, y) != mapping::CellState::kFree;
  };
  int checked = 0;
  for (std::size_t i = 0; i < anyangle->size(); i += step) {
    const ScenarioQuery& q = (*anyangle)[i];
    const Point2 s = MovingAiCornerToMap(q.start_x, q.start_y, h);
    const Point2 g = MovingAiCornerToMap(q.goal_x, q.goal_y, h);
    auto r = planner.Plan(s, g);
    if (q.reference_length < 0) {
      ASSERT_FALSE(r) << name << " query " << i << " should be unreachable";
      EXPECT_EQ(r.error().code, ErrorCode::kNoPath) << r.error().ToString();
      continue;
    }
    ASSERT_TRUE(r) << name << " query " << i << ": " << r.error().ToString();
    const double length = r->path.length_m;
    ASSERT_NEAR(length, q.reference_length, 1e-4 * q.reference_length)
        << name << " query " << i << " (" << q.start_x << "," << q.start_y << ") -> (" << q.goal_x
        << "," << q.goal_y << ")";
    const double octile_length = (*octile)[i].reference_length;
    if (!exceptions.count({name + ".map.scen", static_cast<int>(i)})) {
      EXPECT_LE(length, octile_length + 1e-5) << name << " query " << i;
    }
    EXPECT_NEAR(length, Length(r->path.waypoints), 1e-9);
    // Independent visibility check of every segment (brute force, so on a sample).
    if (i % 50 == 0) {
      for (std::size_t k = 1; k < r->path.waypoints.size(); ++k) {
        ASSERT_TRUE(
            testing::ReferenceVisible(blocked, r->path.waypoints[k - 1], r->path.waypoints[k]))
            << name << " query " << i << " segment " << k;
      }
    }
    ++checked;
  }
  EXPECT_GT(checked, 0);
}

INSTANTIATE_TEST_SUITE_P(
    MovingAi, ExactBenchmarkTest,
    ::testing::Values("dao/arena", "dao/arena2", "dao/brc202d", "dao/den312d", "dao/den520d",
                      "dao/hrt201n", "dao/lak303d", "dao/ost003d", "da2/ca_cave", "da2/ht_chantry",
                      "da2/ht_mansion_n", "da2/lt_gallowstemplar_n", "da2/lt_hangedman",
                      "rooms/8room_000", "rooms/16room_000", "rooms/32room_000", "rooms/64room_000",
                      "mazes/maze512-1-0", "mazes/maze512-4-0", "mazes/maze512-16-0",
                      "mazes/maze512-32-0"),
    [](const ::testing::TestParamInfo<std::string>& info) {
      std::string n = info.param;
      for (char& c : n) {
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      }
      return n;
    });

TEST(ExactBenchmarkTest, PublishedArenaOptimaAreMatched) {
  FLOORNAV_REQUIRE_DATA("planning/anyangle-published/dao/arena.map.scen");
  auto grid = LoadMovingAiMap(floornav::testing::DataPath("planning/maps/dao/arena.map"));
  ASSERT_TRUE(grid);
  auto published = LoadMovingAiScenarios(
      floornav::testing::DataPath("planning/anyangle-published/dao/arena.map.scen"));
  ASSERT_TRUE(published) << published.error().ToString();
  PlannerOptions options;
  options.exact = true;
  VisibilityPlanner planner(options);
  ASSERT_TRUE(planner.SetMap(*grid));
  for (std::size_t i = 0; i < published->size(); ++i) {
    const auto& q = (*published)[i];
    auto r = planner.Plan(MovingAiCornerToMap(q.start_x, q.start_y, grid->height()),
                          MovingAiCornerToMap(q.goal_x, q.goal_y, grid->height()));
    ASSERT_TRUE(r);
    // Six significant digits.
    EXPECT_NEAR(r->path.length_m, q.reference_length, 1e-5 * std::max(1.0, q.reference_length))
        << "query " << i;
  }
}

}  // namespace
}  // namespace floornav::planning
