#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::app {
namespace {

using ::testing::HasSubstr;
using testing::RunFloornav;

std::string Data(const std::string& rel) { return floornav::testing::DataPath(rel).string(); }

TEST(PlanCliTest, PlansOnARosMapAndPrintsLengthWaypointsGraphAndTime) {
  FLOORNAV_REQUIRE_DATA("maps/willow_garage/willow-full-0.05.yaml");
  auto r =
      RunFloornav(FLOORNAV_EXE, "plan --map " + Data("maps/willow_garage/willow-full-0.05.yaml") +
                                    " --from 10,10 --to 40,30");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("status: ok"));
  EXPECT_THAT(r.out, HasSubstr("length:"));
  EXPECT_THAT(r.out, HasSubstr("waypoints:"));
  EXPECT_THAT(r.out, HasSubstr("corners"));
  EXPECT_THAT(r.out, HasSubstr("time:"));
}

TEST(PlanCliTest, JsonOnAMovingAiMapUsesCellCorners) {
  FLOORNAV_REQUIRE_DATA("planning/maps/dao/arena.map");
  // Query 1 of arena.map.scen: (1, 12) -> (1, 10), length 2 in both conventions.
  auto r =
      RunFloornav(FLOORNAV_EXE, "plan --json --exact --map " + Data("planning/maps/dao/arena.map") +
                                    " --from 1,12 --to 1,10");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_NEAR(j["length"].get<double>(), 2.0, 1e-9);
  EXPECT_EQ(j["waypoints"].front(), nlohmann::json::array({1.0, 12.0}));
  EXPECT_EQ(j["waypoints"].back(), nlohmann::json::array({1.0, 10.0}));
  EXPECT_TRUE(j.contains("graph_nodes"));
  EXPECT_TRUE(j.contains("plan_ms"));
}

TEST(PlanCliTest, ScenarioPrintsOneJsonObjectPerQueryWithReferenceLengths) {
  FLOORNAV_REQUIRE_DATA("planning/anyangle/dao/arena.map.scen");
  auto r =
      RunFloornav(FLOORNAV_EXE, "plan --json --exact --map " + Data("planning/maps/dao/arena.map") +
                                    " --scen " + Data("planning/anyangle/dao/arena.map.scen"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream lines(r.out);
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    const auto j = nlohmann::json::parse(line);
    ASSERT_EQ(j["status"], "ok") << line;
    EXPECT_NEAR(j["length"].get<double>(), j["reference_length"].get<double>(),
                1e-4 * j["reference_length"].get<double>())
        << line;
    EXPECT_TRUE(j.contains("time_ms"));
    ++n;
  }
  EXPECT_GT(n, 100);
  EXPECT_THAT(r.err, HasSubstr("match the reference"));
}

TEST(PlanCliTest, PngDrawsThePlan) {
  FLOORNAV_REQUIRE_DATA("planning/maps/dao/arena.map");
  floornav::testing::TempDir dir;
  auto r = RunFloornav(FLOORNAV_EXE, "plan --exact --map " + Data("planning/maps/dao/arena.map") +
                                         " --from 3,3 --to 45,45 --png " + dir.File("p.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream png(dir.File("p.png"), std::ios::binary);
  char magic[4] = {};
  png.read(magic, 4);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
}

TEST(PlanCliTest, BadInputGivesClearErrors) {
  floornav::testing::TempDir dir;
  std::ofstream(dir.File("bad.map")) << "type octile\nheight 3\nwidth x\nmap\n...\n";
  auto bad =
      RunFloornav(FLOORNAV_EXE, "plan --map " + dir.File("bad.map") + " --from 0,0 --to 1,1");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.err, HasSubstr("bad.map:3"));
  auto missing =
      RunFloornav(FLOORNAV_EXE, "plan --map " + dir.File("none.yaml") + " --from 0,0 --to 1,1");
  EXPECT_EQ(missing.exit_code, 1);
  auto usage =
      RunFloornav(FLOORNAV_EXE, "plan --map " + dir.File("bad.map") + " --from '0;0' --to 1,1");
  EXPECT_EQ(usage.exit_code, 2);
  EXPECT_THAT(usage.err, HasSubstr("--from"));
  auto no_goal = RunFloornav(FLOORNAV_EXE, "plan --map " + dir.File("bad.map") + " --from 0,0");
  EXPECT_EQ(no_goal.exit_code, 2);
}

TEST(PlanCliTest, OutsideTheMapAndNanAreRejected) {
  FLOORNAV_REQUIRE_DATA("planning/maps/dao/arena.map");
  auto out = RunFloornav(FLOORNAV_EXE, "plan --exact --map " + Data("planning/maps/dao/arena.map") +
                                           " --from 3,3 --to 450,45");
  EXPECT_EQ(out.exit_code, 1);
  EXPECT_THAT(out.err, HasSubstr("outside the map"));
  auto nan = RunFloornav(FLOORNAV_EXE, "plan --exact --map " + Data("planning/maps/dao/arena.map") +
                                           " --from nan,3 --to 4,4");
  EXPECT_EQ(nan.exit_code, 2);
}

}  // namespace
}  // namespace floornav::app
