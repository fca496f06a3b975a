// `floornav map`: replay of a simulator recording into a ROS map, end to end through the CLI.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "floornav/app/testing_cli.h"
#include "floornav/camera/camera_file.h"
#include "floornav/core/testing/test_support.h"
#include "floornav/mapping/map_io.h"
#include "floornav/mapping/testing/synthetic_camera.h"
#include "floornav/mapping/vote_io.h"

namespace floornav::app {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::RunFloornav;

class MapCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new floornav::testing::TempDir();
    recording_ = dir_->File("rec");
    // Down the office corridor and into the first room's doorway: a few dozen frames.
    const auto r = RunFloornav(FLOORNAV_EXE,
                               "record --world office --path '4.0,7.5;4.45,6.2' "
                               "--every 3 --out " +
                                   recording_);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static floornav::testing::TempDir* dir_;
  static std::string recording_;
};
floornav::testing::TempDir* MapCliTest::dir_ = nullptr;
std::string MapCliTest::recording_;

TEST_F(MapCliTest, LabelsAndTruePosesMakeARosMapPictureAndVotes) {
  floornav::testing::TempDir out;
  const auto r = RunFloornav(FLOORNAV_EXE, "map --recording " + recording_ +
                                               " --use-labels --use-truth-pose -o " +
                                               out.File("m.yaml") + " --png " + out.File("m.png") +
                                               " --votes " + out.File("m.votes"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("cells:"));
  EXPECT_THAT(r.out, HasSubstr("bytes"));
  EXPECT_THAT(r.out, HasSubstr("time per frame"));
  auto map = mapping::LoadRosMap(out.File("m.yaml"));
  ASSERT_TRUE(map) << map.error().message;
  std::size_t free = 0, occupied = 0;
  for (auto c : map->cells()) {
    free += c == mapping::CellState::kFree;
    occupied += c == mapping::CellState::kOccupied;
  }
  EXPECT_GT(free, 1000u);
  EXPECT_GT(occupied, 50u);
  // The corridor the robot drove along is free.
  EXPECT_EQ(map->StateAt(Point2{4.2, 7.5}), mapping::CellState::kFree);
  EXPECT_TRUE(fs::exists(out.File("m.png")));
  auto votes = mapping::LoadVotes(out.File("m.votes"));
  ASSERT_TRUE(votes) << votes.error().message;
  EXPECT_EQ(votes->ToOccupancyGrid().cells(), map->cells());
}

TEST_F(MapCliTest, VisionAndOdometryByDefaultWithJsonStatistics) {
  floornav::testing::TempDir out;
  const auto r = RunFloornav(
      FLOORNAV_EXE, "map --recording " + recording_ + " -o " + out.File("m.yaml") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["poses"], "odometry");
  EXPECT_EQ(j["masks"], "vision");
  EXPECT_GT(j["frames"].get<int>(), 5);
  EXPECT_GT(j["free_cells"].get<int>(), 500);
  EXPECT_GT(j["bytes_per_mapped_m2"].get<double>(), 0.0);
  EXPECT_TRUE(fs::exists(out.File("m.pgm")));
}

TEST_F(MapCliTest, ResumingFromVotesKeepsWhatWasMapped) {
  floornav::testing::TempDir out;
  auto first =
      RunFloornav(FLOORNAV_EXE, "map --recording " + recording_ +
                                    " --use-labels --use-truth-pose --max-frames 3 -o " +
                                    out.File("a.yaml") + " --votes " + out.File("a.votes"));
  ASSERT_EQ(first.exit_code, 0) << first.err;
  auto second = RunFloornav(FLOORNAV_EXE, "map --recording " + recording_ +
                                              " --use-labels --use-truth-pose --resume " +
                                              out.File("a.votes") + " -o " + out.File("b.yaml"));
  ASSERT_EQ(second.exit_code, 0) << second.err;
  auto a = mapping::LoadRosMap(out.File("a.yaml"));
  auto b = mapping::LoadRosMap(out.File("b.yaml"));
  ASSERT_TRUE(a && b);
  std::size_t known_a = 0, known_b = 0;
  for (auto c : a->cells()) known_a += c != mapping::CellState::kUnknown;
  for (auto c : b->cells()) known_b += c != mapping::CellState::kUnknown;
  EXPECT_GT(known_b, known_a);
}

TEST_F(MapCliTest, UsageErrorsExitTwo) {
  floornav::testing::TempDir out;
  auto no_output = RunFloornav(FLOORNAV_EXE, "map --recording " + recording_);
  EXPECT_EQ(no_output.exit_code, 2);
  auto bad_ext =
      RunFloornav(FLOORNAV_EXE, "map --recording " + recording_ + " -o " + out.File("m.png"));
  EXPECT_EQ(bad_ext.exit_code, 2);
  EXPECT_THAT(bad_ext.err, HasSubstr(".yaml"));
  auto no_dir =
      RunFloornav(FLOORNAV_EXE, "map --recording " + recording_ + " -o " + out.File("nope/m.yaml"));
  EXPECT_EQ(no_dir.exit_code, 2);
  EXPECT_TRUE(fs::is_empty(out.path()));
}

TEST_F(MapCliTest, RuntimeFailuresExitOneAndWriteNothing) {
  floornav::testing::TempDir out;
  auto missing = RunFloornav(FLOORNAV_EXE,
                             "map --recording " + out.File("none") + " -o " + out.File("m.yaml"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, HasSubstr("none"));
  // A camera file for another image size than the recording's frames.
  camera::CameraFile file;
  file.camera = mapping::testing::MakePinholeFloorCamera(320, 240, 0.6, 0.5, 250, 0.1);
  file.has_floor_to_base = true;
  ASSERT_TRUE(camera::SaveCameraFile(out.File("small.yaml"), file));
  auto wrong_size =
      RunFloornav(FLOORNAV_EXE, "map --recording " + recording_ + " --use-labels --camera " +
                                    out.File("small.yaml") + " -o " + out.File("m.yaml"));
  EXPECT_EQ(wrong_size.exit_code, 1);
  EXPECT_THAT(wrong_size.err, HasSubstr("320x240"));
  auto bad_resume =
      RunFloornav(FLOORNAV_EXE, "map --recording " + recording_ + " --use-labels --resume " +
                                    out.File("small.yaml") + " -o " + out.File("m.yaml"));
  EXPECT_EQ(bad_resume.exit_code, 1);
  EXPECT_THAT(bad_resume.err, HasSubstr("magic"));
  EXPECT_FALSE(fs::exists(out.File("m.yaml")));
  EXPECT_FALSE(fs::exists(out.File("m.pgm")));
}

}  // namespace
}  // namespace floornav::app
