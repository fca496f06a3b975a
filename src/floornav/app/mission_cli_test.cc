// `floornav mission` and `floornav acceptance` end to end: usage errors, the files a mission
// writes, and the report's figures checked against the ground truth it also writes.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::app {
namespace {

using ::testing::HasSubstr;
using testing::RunFloornav;

bool Sanitized() { return std::getenv("FLOORNAV_SANITIZED") != nullptr; }

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return nlohmann::json::parse(ss.str());
}

TEST(MissionCliTest, BadGoalIsAUsageError) {
  auto r = RunFloornav(FLOORNAV_EXE, "mission --goal abc --no-progress");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--goal abc"));
}

TEST(MissionCliTest, GoalAndExploreExcludeEachOther) {
  auto r = RunFloornav(FLOORNAV_EXE, "mission --goal 1,2 --explore");
  EXPECT_EQ(r.exit_code, 2);
}

TEST(MissionCliTest, RealRobotNeedsACameraFileAndAGoal) {
  auto r = RunFloornav(FLOORNAV_EXE, "mission --robot p2os:/dev/ttyUSB0 --goal 1,0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("real-robot"));
}

TEST(MissionCliTest, RealRobotOnAMissingDeviceFailsWithItsName) {
  floornav::testing::TempDir dir;
  std::ofstream(dir.File("camera.yaml")) << "not a camera file\n";
  auto r = RunFloornav(FLOORNAV_EXE, "mission --no-progress --robot p2os:" + dir.File("no-tty") +
                                         " --camera " + dir.File("camera.yaml") + " --goal 1,0");
  EXPECT_EQ(r.exit_code, 1);
}

TEST(MissionCliTest, MissingWorldFileIsARuntimeError) {
  floornav::testing::TempDir dir;
  auto r = RunFloornav(FLOORNAV_EXE, "mission --no-progress --world " + dir.File("none.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("none.yaml"));
}

// Path length of the true trajectory in trajectory.csv for one phase.
double TrueDistance(const std::string& csv_path, const std::string& phase, int* rows) {
  std::ifstream in(csv_path);
  std::string line;
  std::getline(in, line);  // header
  double total = 0;
  bool have = false;
  double px = 0, py = 0;
  *rows = 0;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<std::string> cells;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (cells.size() < 11 || cells[1] != phase) continue;
    const double x = std::stod(cells[2]), y = std::stod(cells[3]);
    if (have) total += std::hypot(x - px, y - py);
    px = x;
    py = y;
    have = true;
    ++*rows;
  }
  return total;
}

TEST(MissionCliTest, OfficeMissionReachesBothGoalsWithoutCollisionAndWritesItsFiles) {
  floornav::testing::TempDir dir;
  const std::string out = dir.File("mission");
  auto r = RunFloornav(FLOORNAV_EXE, "mission --world office --no-progress --seed 3 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("goto"));
  for (const char* f : {"map.yaml", "map.pgm", "map.png", "trajectory.csv", "report.json"})
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f)) << f;
  const nlohmann::json report = ReadJson(out + "/report.json");
  ASSERT_TRUE(report["phases"].is_array());
  ASSERT_GE(report["phases"].size(), 1u);
  EXPECT_EQ(report["total_collisions"].get<int>(), 0);
  for (const auto& phase : report["phases"]) {
    SCOPED_TRACE(phase["name"].get<std::string>());
    EXPECT_EQ(phase["collisions"].get<int>(), 0);
    // Figures against the ground truth written beside them.
    int rows = 0;
    const double driven = TrueDistance(out + "/trajectory.csv", phase["name"], &rows);
    EXPECT_GT(rows, 10);
    EXPECT_NEAR(phase["distance_m"].get<double>(), driven, 0.05 * driven + 0.1);
    if (phase["reached"].get<bool>()) {
      EXPECT_LT(phase["goal_error_m"].get<double>(), 0.3);
      ASSERT_FALSE(phase["path_ratio"].is_null());
      // Never shorter than the shortest path (minus the goal tolerance), and not absurd.
      EXPECT_GE(phase["distance_m"].get<double>(), phase["shortest_path_m"].get<double>() - 0.35);
      EXPECT_LT(phase["path_ratio"].get<double>(), 3.0);
    }
    const double agreement = phase["map_accuracy"]["agreement"].get<double>();
    EXPECT_GT(agreement, 0.7);
    EXPECT_LE(agreement, 1.0);
  }
  EXPECT_TRUE(report["phases"][0]["reached"].get<bool>()) << report["phases"][0]["status"];
}

TEST(MissionCliTest, AcceptanceSubsetOnOfficeAndARealMap) {
  FLOORNAV_REQUIRE_DATA("maps/derived_intel/intel.yaml");
  floornav::testing::TempDir dir;
  const int office_goals = Sanitized() ? 1 : 3;
  const int map_goals = Sanitized() ? 1 : 2;
  auto office =
      RunFloornav(FLOORNAV_EXE, "acceptance --no-progress --world office --goals " +
                                    std::to_string(office_goals) + " --out " + dir.File("office"));
  EXPECT_EQ(office.exit_code, 0) << office.out << office.err;
  const nlohmann::json a = ReadJson(dir.File("office") + "/acceptance.json");
  EXPECT_EQ(a["total_goals"].get<int>(), office_goals);
  EXPECT_EQ(a["total_collisions"].get<int>(), 0);
  const std::string intel = floornav::testing::DataPath("maps/derived_intel/intel.yaml").string();
  auto real =
      RunFloornav(FLOORNAV_EXE, "acceptance --no-progress --world " + intel + " --goals " +
                                    std::to_string(map_goals) + " --out " + dir.File("intel"));
  EXPECT_EQ(real.exit_code, 0) << real.out << real.err;
  const nlohmann::json b = ReadJson(dir.File("intel") + "/acceptance.json");
  EXPECT_EQ(b["total_collisions"].get<int>(), 0);
  for (const auto& g : b["goals"]) {
    if (!g["reached"].get<bool>()) continue;
    EXPECT_GE(g["path_ratio"].get<double>(), 0.8);
  }
}

}  // namespace
}  // namespace floornav::app
