// `floornav mission` and `floornav acceptance` end to end: usage errors, the files a mission
// writes, and the report's figures checked against the ground truth it also writes.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::app {
namespace {

using ::testing::HasSubstr;
using testing::ReadJson;
using testing::RunFloornav;

bool Sanitized() { return std::getenv("FLOORNAV_SANITIZED") != nullptr; }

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

// Goals the robot could never reach end the run before it starts, with the reason.
TEST(MissionCliTest, AGoalInsideAWallOutsideTheWorldOrTooCloseToAWallIsRefused) {
  floornav::testing::TempDir dir;
  struct Case {
    const char* goal;
    const char* why;
  };
  for (const Case& c : {Case{"10,5", "inside a wall"}, Case{"500,500", "outside the world"},
                        Case{"0.1,0.1", "too close to an obstacle"}}) {
    SCOPED_TRACE(c.goal);
    auto r = RunFloornav(FLOORNAV_EXE, std::string("mission --no-progress --goal ") + c.goal +
                                           " --out " + dir.File("out"));
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr(c.why));
    EXPECT_FALSE(std::filesystem::exists(dir.File("out/report.json")));
  }
}

TEST(MissionCliTest, MissingWorldFileIsARuntimeError) {
  floornav::testing::TempDir dir;
  auto r = RunFloornav(FLOORNAV_EXE, "mission --no-progress --world " + dir.File("none.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("none.yaml"));
}

// The rows of a trajectory.csv after its header, each split at every comma (the numeric
// columns come first; a quoted status may hold commas of its own).
std::vector<std::vector<std::string>> TrajectoryRows(const std::string& csv_path) {
  std::ifstream in(csv_path);
  std::string line;
  std::getline(in, line);  // header
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<std::string>& cells = rows.emplace_back();
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
  }
  return rows;
}

// Path length of the true trajectory in trajectory.csv for one phase.
double TrueDistance(const std::string& csv_path, const std::string& phase, int* rows) {
  double total = 0;
  bool have = false;
  double px = 0, py = 0;
  *rows = 0;
  for (const std::vector<std::string>& cells : TrajectoryRows(csv_path)) {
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

TEST(MissionCliTest, OfficeMissionWritesItsFilesAndReportsFiguresConsistentWithTheTruth) {
  floornav::testing::TempDir dir;
  const std::string out = dir.File("mission");
  auto r = RunFloornav(FLOORNAV_EXE, "mission --world office --no-progress --seed 3 --timeout " +
                                         std::string(Sanitized() ? "40" : "150") + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("goto"));
  for (const char* f : {"map.yaml", "map.pgm", "map.png", "trajectory.csv", "report.json"})
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f)) << f;
  const nlohmann::json report = ReadJson(out + "/report.json");
  ASSERT_TRUE(report["phases"].is_array());
  ASSERT_GE(report["phases"].size(), 1u);
  int collisions = 0;
  for (const auto& phase : report["phases"]) {
    SCOPED_TRACE(phase["name"].get<std::string>());
    collisions += phase["collisions"].get<int>();
    // Figures against the ground truth written beside them.
    int rows = 0;
    const double driven = TrueDistance(out + "/trajectory.csv", phase["name"], &rows);
    EXPECT_GE(rows, 2);  // a phase may be short (the survey of a well-mapped room: 1 s)
    EXPECT_NEAR(phase["distance_m"].get<double>(), driven, 0.05 * driven + 0.1);
    if (phase["reached"].get<bool>()) {
      // Reached means within the goal tolerance (0.15 m) of the goal by the navigator's own
      // estimate (the true error is at most that plus the estimate's error), and truly within
      // 0.5 m.
      EXPECT_LE(phase["goal_error_m"].get<double>(),
                0.15 + phase["final_position_error_m"].get<double>() + 0.02);
      EXPECT_LT(phase["goal_error_m"].get<double>(), 0.5);
      ASSERT_FALSE(phase["path_ratio"].is_null());
      // Never shorter than the shortest path (minus the goal tolerance).
      EXPECT_GE(phase["distance_m"].get<double>(), phase["shortest_path_m"].get<double>() - 0.35);
    }
    const double agreement = phase["map_accuracy"]["agreement"].get<double>();
    EXPECT_GE(agreement, 0.0);
    EXPECT_LE(agreement, 1.0);
  }
  EXPECT_EQ(report["total_collisions"].get<int>(), collisions);
}

TEST(MissionCliTest, AcceptanceSubsetOnOfficeAndARealMapWritesAConsistentReport) {
  FLOORNAV_REQUIRE_DATA("maps/derived_intel/intel.yaml");
  floornav::testing::TempDir dir;
  const int office_goals = Sanitized() ? 1 : 3;
  const int map_goals = Sanitized() ? 1 : 2;
  const std::string intel = floornav::testing::DataPath("maps/derived_intel/intel.yaml").string();
  struct Case {
    std::string world;
    int goals;
    std::string out;
  };
  for (const Case& c : {Case{"office", office_goals, dir.File("office")},
                        Case{intel, map_goals, dir.File("intel")}}) {
    SCOPED_TRACE(c.world);
    auto r =
        RunFloornav(FLOORNAV_EXE, "acceptance --no-progress --goal-timeout 80 --world " + c.world +
                                      " --goals " + std::to_string(c.goals) + " --out " + c.out);
    // 0: the criteria are met; 1: the run finished and says why they are not.
    ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
    if (r.exit_code == 1) {
      EXPECT_THAT(r.err, HasSubstr("acceptance failed"));
    }
    const nlohmann::json a = ReadJson(c.out + "/acceptance.json");
    EXPECT_EQ(a["total_goals"].get<int>(), c.goals);
    int reached = 0, collisions = 0;
    for (const auto& g : a["goals"]) {
      collisions += g["collisions"].get<int>();
      if (!g["reached"].get<bool>()) continue;
      ++reached;
      EXPECT_GE(g["distance_m"].get<double>(), g["shortest_path_m"].get<double>() - 0.6);
    }
    EXPECT_EQ(a["total_reached"].get<int>(), reached);
    EXPECT_EQ(a["total_collisions"].get<int>(), collisions);
  }
}

// Every acceptance goal starts with a fresh navigator that knows the true pose, also when the
// last goal timed out with the robot still driving or turning (4 s goals end mid-motion): the
// first row of every goal has the estimate on the truth. trajectory.csv pairs each estimate
// with the true pose of the same instant.
TEST(MissionCliTest, AcceptanceStartsEveryGoalOnTheTruePoseEvenWhileTheRobotMoves) {
  floornav::testing::TempDir dir;
  const std::string out = dir.File("office");
  auto r = RunFloornav(
      FLOORNAV_EXE,
      "acceptance --no-progress --world office --goals 4 --goal-timeout 4 --out " + out);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
  std::string phase;
  int goals = 0, moving_starts = 0;
  double last_linear = 0, last_angular = 0;
  for (const std::vector<std::string>& cells : TrajectoryRows(out + "/trajectory-office.csv")) {
    ASSERT_GE(cells.size(), 10u);
    if (cells[1] != phase) {
      phase = cells[1];
      ++goals;
      SCOPED_TRACE(phase);
      if (goals > 1 && (std::abs(last_linear) > 0.05 || std::abs(last_angular) > 0.1))
        ++moving_starts;
      // time, phase, true x y yaw, estimated x y yaw (4 decimals)
      EXPECT_NEAR(std::stod(cells[5]), std::stod(cells[2]), 1e-3);
      EXPECT_NEAR(std::stod(cells[6]), std::stod(cells[3]), 1e-3);
      EXPECT_NEAR(std::stod(cells[7]), std::stod(cells[4]), 2e-3);
    }
    last_linear = std::stod(cells[8]);
    last_angular = std::stod(cells[9]);
  }
  EXPECT_EQ(goals, 4);
  EXPECT_GE(moving_starts, 1);  // the case this test is about did happen
}

// Continuous mode with a crowd: one robot, its calibrated camera, people added, and one pose
// estimate for the whole run: where a goal begins, the estimate goes on from the last row
// (no reset to the truth, no carrying), and the true pose does too.
TEST(MissionCliTest, AcceptanceContinuousKeepsOneEstimateWithItsCalibratedCameraAndPeople) {
  floornav::testing::TempDir dir;
  const std::string out = dir.File("office");
  auto r = RunFloornav(FLOORNAV_EXE,
                       "acceptance --no-progress --continuous --people 3 --world office --goals 2 "
                       "--goal-timeout 60 --out " +
                           out);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
  const nlohmann::json a = ReadJson(out + "/acceptance.json");
  EXPECT_TRUE(a["continuous"].get<bool>());
  EXPECT_EQ(a["worlds"][0]["people"].get<int>(), 4);  // the office's own and three added
  EXPECT_THAT(a["worlds"][0]["camera"].get<std::string>(), HasSubstr("calibrated"));
  int false_reached = 0;
  for (const auto& g : a["goals"]) {
    false_reached += g["false_reached"].get<bool>();
    EXPECT_EQ(g["carried_m"].get<double>(), 0.0);
  }
  EXPECT_EQ(a["total_false_reached"].get<int>(), false_reached);
  std::string phase;
  std::vector<double> last;
  int starts = 0;
  for (const std::vector<std::string>& cells : TrajectoryRows(out + "/trajectory-office.csv")) {
    ASSERT_GE(cells.size(), 8u);
    std::vector<double> row;
    for (int i = 2; i < 8; ++i) row.push_back(std::stod(cells[i]));
    if (cells[1] != phase && !last.empty()) {
      ++starts;
      // true x y, estimated x y: one cycle's motion at most (a relocalization after a failed
      // goal forgets the estimate on purpose)
      const bool relocalizes = cells[1].starts_with("relocalize");
      for (int i : {0, 1, 3, 4}) {
        if (i < 2 || !relocalizes) {
          EXPECT_NEAR(row[i], last[i], 0.15) << cells[1];
        }
      }
    }
    phase = cells[1];
    last = row;
  }
  EXPECT_GE(starts, 1);
}

// Continuous mode in a validation building (jsk_eng6_3f, validation seed 1000, 5 people
// added): one robot, its calibrated camera, no resets. Every goal is truly reached, none is
// called reached from elsewhere, no collision (docs/mission.md, continuous mode: one goal
// missed is a 20-point regression).
TEST(MissionCliTest, AcceptanceContinuousInAValidationBuildingReachesEveryGoal) {
  FLOORNAV_REQUIRE_DATA("maps/jsk_eng6_3f/eng6-3f-0.05.yaml");
  floornav::testing::TempDir dir;
  const std::string jsk =
      floornav::testing::DataPath("maps/jsk_eng6_3f/eng6-3f-0.05.yaml").string();
  const int goals = Sanitized() ? 1 : 5;
  auto r = RunFloornav(FLOORNAV_EXE, "acceptance --no-progress --continuous --seed 1000 --world " +
                                         jsk + " --goals " + std::to_string(goals) + " --out " +
                                         dir.File("jsk"));
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  const nlohmann::json a = ReadJson(dir.File("jsk/acceptance.json"));
  EXPECT_TRUE(a["continuous"].get<bool>());
  EXPECT_EQ(a["worlds"][0]["people"].get<int>(), 5);
  EXPECT_EQ(a["total_reached"].get<int>(), goals);
  EXPECT_EQ(a["total_false_reached"].get<int>(), 0);
  EXPECT_EQ(a["total_collisions"].get<int>(), 0);
}

// The acceptance criteria (every goal reached within 0.5 m of the truth, no collision) on a
// real building map, ACES (a SLAM map of a university building), with random goals 2-12 m
// apart. `make acceptance` runs the full 4 x 20; its figures are in CHANGELOG.md.
TEST(MissionCliTest, AcceptanceOnTheAcesBuildingMapReachesEveryGoalWithoutCollisions) {
  FLOORNAV_REQUIRE_DATA("maps/derived_aces/aces.yaml");
  floornav::testing::TempDir dir;
  const std::string aces = floornav::testing::DataPath("maps/derived_aces/aces.yaml").string();
  const int goals = Sanitized() ? 1 : 4;
  auto r = RunFloornav(FLOORNAV_EXE, "acceptance --no-progress --world " + aces + " --goals " +
                                         std::to_string(goals) + " --out " + dir.File("aces"));
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  const nlohmann::json a = ReadJson(dir.File("aces/acceptance.json"));
  EXPECT_EQ(a["total_reached"].get<int>(), goals);
  EXPECT_EQ(a["total_collisions"].get<int>(), 0);
  for (const auto& g : a["goals"]) {
    // Reached means truly there, by a route not much longer than the shortest one.
    EXPECT_TRUE(g["reached"].get<bool>()) << g["status"];
    EXPECT_LT(g["path_ratio"].get<double>(), 1.5);
  }
}

}  // namespace
}  // namespace floornav::app
