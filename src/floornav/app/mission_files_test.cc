// The real robot's companion file of trajectory.csv: raw odometry and sonar per cycle; what an
// autosave writes; a report with bytes that are not UTF-8.
#include "floornav/app/mission_files.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "floornav/core/file_util.h"
#include "floornav/core/testing/test_support.h"
#include "floornav/mapping/map_io.h"

namespace floornav::app {
namespace {

TEST(RobotSensorsCsvTest, OneLinePerCycleWithOdometryLinkAndEverySonar) {
  eval::RobotSensorRow up;
  up.time_s = 0.1;
  up.odometry.T_odom_base = {1.0, -0.5, 0.25};
  up.odometry.linear_mps = 0.3;
  up.sonar_m = {0.5, 5.0, 1.25};
  eval::RobotSensorRow down;
  down.time_s = 0.2;
  down.link_up = false;
  down.odometry = up.odometry;
  EXPECT_EQ(RobotSensorsCsv({up, down}),
            "time_s,link_up,odom_x,odom_y,odom_yaw,odom_linear_mps,odom_angular_radps,sonar_0,"
            "sonar_1,sonar_2\n"
            "0.10,1,1.0000,-0.5000,0.2500,0.300,0.000,0.500,5.000,1.250\n"
            "0.20,0,1.0000,-0.5000,0.2500,0.300,0.000,,,\n");
}

// A small run: a 20 x 10 cell free map, two cycles.
eval::MissionRun SmallRun() {
  eval::MissionRun run;
  run.picture.map =
      mapping::OccupancyGrid({20, 10, 0.05, {-0.5, -0.25}}, mapping::CellState::kFree);
  for (double t : {0.0, 0.1})
    run.picture.rows.push_back({t, "goto", {t, 0, 0}, {t, 0, 0}, {}, nav::Mode::kGoTo});
  run.report.world = "office";
  return run;
}

TEST(MissionStateTest, AnAutosaveWritesTheMapPairTrajectoryAndReportButNoPictures) {
  floornav::testing::TempDir dir;
  eval::MissionRun run = SmallRun();
  run.report.complete = false;
  ASSERT_TRUE(WriteMissionState(dir.File("out"), run));
  std::set<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir.File("out")))
    names.insert(e.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"map.pgm", "map.yaml", "report.json", "trajectory.csv"}));
  auto map = mapping::LoadRosMap(dir.File("out/map.yaml"));
  ASSERT_TRUE(map) << map.error().ToString();
  EXPECT_EQ(map->width(), 20);
  const auto report = nlohmann::json::parse(*ReadFile(dir.File("out/report.json")));
  EXPECT_EQ(report.at("complete"), false);
  EXPECT_TRUE(report.at("interrupted_by").is_null());
}

// Saves handed over faster than the disk takes them: the newest is on disk once Finish returns,
// and nothing is written after it.
TEST(MissionStateTest, TheAutosaveWriterLeavesTheNewestSaveAndNothingAfterFinish) {
  floornav::testing::TempDir dir;
  AutosaveWriter writer(dir.File("out"));
  for (int i = 1; i <= 20; ++i) {
    eval::MissionRun run = SmallRun();
    run.report.complete = false;
    run.report.sim_time_s = i;
    writer.Save(std::move(run));
  }
  writer.Finish();
  EXPECT_GE(writer.saves_written(), 1);
  const auto report = nlohmann::json::parse(*ReadFile(dir.File("out/report.json")));
  EXPECT_EQ(report.at("sim_time_s"), 20.0);
  writer.Save(SmallRun());  // ignored: finished
  EXPECT_EQ(nlohmann::json::parse(*ReadFile(dir.File("out/report.json"))).at("complete"), false);
}

// A note naming a path that is not UTF-8 (a recording folder's name): the report is written,
// the bad byte replaced by U+FFFD, never an exception that loses the report.
TEST(MissionStateTest, TheFinalReportIsWrittenWhenAFieldIsNotUtf8) {
  floornav::testing::TempDir dir;
  eval::MissionRun run = SmallRun();
  run.report.notes.push_back("recorded 3 frames in /tmp/rec\xff\xfe");
  run.report.interrupted_by = "SIGINT";
  ASSERT_TRUE(WriteMissionFiles(dir.File("out"), run));
  const auto report = nlohmann::json::parse(*ReadFile(dir.File("out/report.json")));
  EXPECT_EQ(report.at("notes").back(), "recorded 3 frames in /tmp/rec\xEF\xBF\xBD\xEF\xBF\xBD");
  EXPECT_EQ(report.at("interrupted_by"), "SIGINT");
  EXPECT_TRUE(std::filesystem::exists(dir.File("out/map.png")));
}

}  // namespace
}  // namespace floornav::app
