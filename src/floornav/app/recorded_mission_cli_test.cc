// A simulated mission through the P2OS driver (`--robot p2os-sim`: floornav's real serial
// driver talking to the robot emulator), recorded with `--record`, then re-run offline with
// `floornav replay` and `floornav map --recording`.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::app {
namespace {

using ::testing::HasSubstr;
using testing::ReadJson;
using testing::RunFloornav;

std::vector<nlohmann::json> ReadLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<nlohmann::json> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

// Runs once for all tests below (a mission takes a few seconds).
class RecordedP2osMission : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new floornav::testing::TempDir();
    result_ = new testing::CliResult(
        RunFloornav(FLOORNAV_EXE,
                    "mission --robot p2os-sim --world office --goal 6,7.5 --no-kidnap "
                    "--no-progress --timeout 60 --out " +
                        Out() + " --record " + Rec()));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete dir_;
  }
  static std::string Out() { return dir_->File("out"); }
  static std::string Rec() { return dir_->File("rec"); }
  static floornav::testing::TempDir* dir_;
  static testing::CliResult* result_;
};
floornav::testing::TempDir* RecordedP2osMission::dir_ = nullptr;
testing::CliResult* RecordedP2osMission::result_ = nullptr;

TEST_F(RecordedP2osMission, ReachesTheGoalThroughTheP2osDriverWithoutCollisions) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err;
  EXPECT_THAT(result_->out, HasSubstr("p2os-sim robot"));
  const nlohmann::json report = ReadJson(Out() + "/report.json");
  EXPECT_EQ(report["robot"], "p2os-sim");
  ASSERT_EQ(report["phases"].size(), 1u);
  const auto& phase = report["phases"][0];
  EXPECT_TRUE(phase["reached"].get<bool>()) << phase["status"];
  EXPECT_EQ(phase["collisions"].get<int>(), 0);
  EXPECT_LT(phase["goal_error_m"].get<double>(), 0.5);
}

TEST_F(RecordedP2osMission, RecordsEveryFrameWithOdometrySonarCommandAndTruth) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err;
  const nlohmann::json header = ReadJson(Rec() + "/recording.json");
  EXPECT_EQ(header["world"], "office");
  const std::vector<nlohmann::json> frames = ReadLines(Rec() + "/frames.jsonl");
  ASSERT_GT(frames.size(), 20u);
  bool drove = false;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto& f = frames[i];
    SCOPED_TRACE(i);
    EXPECT_EQ(f["index"].get<std::size_t>(), i);
    EXPECT_TRUE(std::filesystem::exists(Rec() + "/" + f["image"].get<std::string>()));
    ASSERT_EQ(f["command"].size(), 2u);
    ASSERT_EQ(f["sonar_ranges_m"].size(), header["sonar_poses"].size());
    ASSERT_EQ(f["true_pose"].size(), 3u);
    if (i > 0) {
      EXPECT_GT(f["time_s"].get<double>(), frames[i - 1]["time_s"].get<double>());
    }
    drove = drove || f["command"][0].get<double>() > 0.1;
  }
  EXPECT_TRUE(drove);
  // Odometry through the driver: it starts at zero and ends near the true distance from the
  // start (the odometry error model drifts a few centimetres over 4 m).
  const auto& first = frames.front();
  const auto& last = frames.back();
  EXPECT_NEAR(first["odom_pose"][0].get<double>(), 0.0, 0.02);
  const double odom_d =
      std::hypot(last["odom_pose"][0].get<double>(), last["odom_pose"][1].get<double>());
  const double true_d =
      std::hypot(last["true_pose"][0].get<double>() - first["true_pose"][0].get<double>(),
                 last["true_pose"][1].get<double>() - first["true_pose"][1].get<double>());
  EXPECT_GT(true_d, 3.0);
  EXPECT_NEAR(odom_d, true_d, 0.1 * true_d);
}

TEST_F(RecordedP2osMission, ReplayAndMapReRunThePipelineOnTheRecording) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err;
  const std::string replay = dir_->File("replay");
  auto r =
      RunFloornav(FLOORNAV_EXE, "replay --no-progress --recording " + Rec() + " --out " + replay);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(replay + "/map.yaml"));
  const nlohmann::json summary = ReadJson(replay + "/replay.json");
  EXPECT_EQ(summary["frames"].get<std::size_t>(), ReadLines(Rec() + "/frames.jsonl").size());
  auto m = RunFloornav(FLOORNAV_EXE, "map --recording " + Rec() + " -o " + dir_->File("map.yaml"));
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_TRUE(std::filesystem::exists(dir_->File("map.yaml")));
}

TEST(RecordedMissionCli, AnUnwritableRecordFolderIsAClearError) {
  floornav::testing::TempDir dir;
  std::ofstream(dir.File("file")) << "x";
  auto r = RunFloornav(FLOORNAV_EXE, "mission --no-progress --no-kidnap --goal 3,7.5 --out " +
                                         dir.File("out") + " --record " + dir.File("file/rec"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("--record"));
}

}  // namespace
}  // namespace floornav::app
