#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"
#include "floornav/robot/recording.h"

namespace floornav::app {
namespace {

using ::testing::HasSubstr;
using testing::RunFloornav;

TEST(SimCliTest, RenderWritesFrameAndLabels) {
  floornav::testing::TempDir dir;
  auto r = RunFloornav(FLOORNAV_EXE, "render --world office --pose 2,7.5,0.1 -o " +
                                         dir.File("f.png") + " --truth " + dir.File("l.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const cv::Mat f = cv::imread(dir.File("f.png"), cv::IMREAD_UNCHANGED);
  const cv::Mat l = cv::imread(dir.File("l.png"), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(f.cols, 768);
  EXPECT_EQ(f.rows, 512);
  EXPECT_EQ(f.channels(), 3);
  ASSERT_EQ(l.type(), CV_8UC1);
  EXPECT_EQ(l.at<std::uint8_t>(500, 384), 100);  // floor in front of the robot
}

TEST(SimCliTest, RenderRejectsBadPoseAndMissingWorld) {
  floornav::testing::TempDir dir;
  auto bad = RunFloornav(FLOORNAV_EXE, "render --pose 1,2 -o " + dir.File("f.png"));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("x,y,yaw"));
  auto nan = RunFloornav(FLOORNAV_EXE, "render --pose 1,nan,0 -o " + dir.File("f.png"));
  EXPECT_EQ(nan.exit_code, 2);
  auto missing = RunFloornav(FLOORNAV_EXE, "render --world nowhere.yaml -o " + dir.File("f.png"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, HasSubstr("nowhere.yaml"));
}

TEST(SimCliTest, RenderCameraFileUnknownKeyNamesFileAndKey) {
  floornav::testing::TempDir dir;
  std::ofstream(dir.File("cam.yaml")) << "mount:\n  hieght_m: 0.5\n";
  auto r = RunFloornav(FLOORNAV_EXE,
                       "render --camera " + dir.File("cam.yaml") + " -o " + dir.File("f.png"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("cam.yaml:2"));
  EXPECT_THAT(r.err, HasSubstr("mount.hieght_m"));
}

TEST(SimCliTest, RecordWritesAReadableRecording) {
  floornav::testing::TempDir dir;
  const std::string out = dir.File("rec");
  auto r = RunFloornav(FLOORNAV_EXE,
                       "record --world office --path \"3,7.5;3.5,7.8\" --every 5 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto rec = robot::ReadRecording(out);
  ASSERT_TRUE(rec) << rec.error().ToString();
  EXPECT_EQ(rec->header.world, "office");
  ASSERT_GE(rec->frames.size(), 3u);
  for (const auto& f : rec->frames) {
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f.image)) << f.image;
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f.labels)) << f.labels;
    EXPECT_EQ(f.sonar_ranges_m.size(), 16u);
    ASSERT_TRUE(f.true_pose.has_value());
  }
  EXPECT_NEAR(rec->frames.back().true_pose->x, 3.5, 0.1);
}

TEST(SimCliTest, RecordRejectsMalformedPath) {
  floornav::testing::TempDir dir;
  auto r = RunFloornav(FLOORNAV_EXE, "record --path \"1,2;3\" --out " + dir.File("rec"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("not x,y"));
}

TEST(SimCliTest, WorldImageDrawsTheOffice) {
  floornav::testing::TempDir dir;
  auto r = RunFloornav(FLOORNAV_EXE, "world-image --world office -o " + dir.File("w.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const cv::Mat w = cv::imread(dir.File("w.png"));
  EXPECT_EQ(w.cols, 22 * 40);
  EXPECT_EQ(w.rows, 17 * 40);
}

TEST(SimCliTest, RosMapRendersAsWorld) {
  FLOORNAV_REQUIRE_DATA("maps/nav2_turtlebot3_world/turtlebot3_world.yaml");
  floornav::testing::TempDir dir;
  const std::string map =
      floornav::testing::DataPath("maps/nav2_turtlebot3_world/turtlebot3_world.yaml").string();
  auto r = RunFloornav(FLOORNAV_EXE, "world-image --world " + map + " -o " + dir.File("w.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto f = RunFloornav(FLOORNAV_EXE, "render --world " + map + " -o " + dir.File("f.png"));
  ASSERT_EQ(f.exit_code, 0) << f.err;
}

}  // namespace
}  // namespace floornav::app
