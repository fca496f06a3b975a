#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::app {
namespace {

using ::testing::HasSubstr;
using testing::RunFloornav;

constexpr const char* kHospital = "vision/hospital-floor";

std::string Photo(const std::string& stem) {
  return floornav::testing::DataPath(std::string(kHospital) + "/images/" + stem + ".png").string();
}

TEST(SegmentCliTest, WritesMasksOfTheInputSizeAndOverlays) {
  FLOORNAV_REQUIRE_DATA(kHospital);
  floornav::testing::TempDir dir;
  auto r = RunFloornav(FLOORNAV_EXE, "segment " + Photo("floor1") + " " + Photo("floor2") +
                                         " --overlay --out-dir " + dir.File("out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* stem : {"floor1", "floor2"}) {
    const cv::Mat image = cv::imread(Photo(stem));
    const cv::Mat mask =
        cv::imread(dir.File(std::string("out/") + stem + ".png"), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(mask.empty()) << stem;
    EXPECT_EQ(mask.type(), CV_8UC1);
    EXPECT_EQ(mask.size(), image.size());
    const cv::Mat overlay = cv::imread(dir.File(std::string("out/") + stem + ".overlay.png"));
    EXPECT_EQ(overlay.size(), image.size());
  }
}

TEST(SegmentCliTest, ScoresMasksAsTextAndJson) {
  FLOORNAV_REQUIRE_DATA(kHospital);
  const std::string masks = floornav::testing::DataPath(std::string(kHospital) + "/masks").string();
  auto text = RunFloornav(
      FLOORNAV_EXE, "segment " + Photo("floor3") + " --profile paper " + "--score-masks " + masks);
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_THAT(text.out, HasSubstr("floor3"));
  EXPECT_THAT(text.out, HasSubstr("mean"));
  auto json = RunFloornav(FLOORNAV_EXE, "--json segment " + Photo("floor3") + " " +
                                            Photo("floor4") + " --score-masks " + masks);
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const auto j = nlohmann::json::parse(json.out);
  EXPECT_EQ(j["images"].size(), 2u);
  EXPECT_EQ(j["profile"], "default");
  const double iou = j["mean"]["iou"];
  EXPECT_GE(iou, 0.0);
  EXPECT_LE(iou, 1.0);
}

TEST(SegmentCliTest, ProfileAndConfigFileChooseTheOptions) {
  FLOORNAV_REQUIRE_DATA(kHospital);
  floornav::testing::TempDir dir;
  std::ofstream(dir.File("c.yaml")) << "vision:\n  profile: paper\n  window_px: 9\n";
  auto r = RunFloornav(FLOORNAV_EXE, "--json --config " + dir.File("c.yaml") + " segment " +
                                         Photo("floor5") + " --out-dir " + dir.File("o"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["profile"], "paper");
  std::ofstream(dir.File("bad.yaml")) << "vision:\n  window_px: 8\n";
  auto bad = RunFloornav(FLOORNAV_EXE, "--config " + dir.File("bad.yaml") + " segment " +
                                           Photo("floor5") + " --out-dir " + dir.File("o"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.err, HasSubstr("window_px"));
}

TEST(SegmentCliTest, UsageErrorsExitTwo) {
  floornav::testing::TempDir dir;
  std::ofstream(dir.File("x.png")) << "not an image";
  EXPECT_EQ(RunFloornav(FLOORNAV_EXE, "segment --out-dir " + dir.File("o")).exit_code, 2);
  EXPECT_EQ(RunFloornav(FLOORNAV_EXE,
                        "segment " + dir.File("missing.png") + " --out-dir " + dir.File("o"))
                .exit_code,
            2);
  auto no_out = RunFloornav(FLOORNAV_EXE, "segment " + dir.File("x.png"));
  EXPECT_EQ(no_out.exit_code, 2);
  EXPECT_THAT(no_out.err, HasSubstr("--out-dir"));
  auto profile = RunFloornav(
      FLOORNAV_EXE, "segment " + dir.File("x.png") + " --profile magic --out-dir " + dir.File("o"));
  EXPECT_EQ(profile.exit_code, 2);
  EXPECT_THAT(profile.err, HasSubstr("magic"));
}

TEST(SegmentCliTest, CorruptImageIsARuntimeFailureNamingTheFile) {
  floornav::testing::TempDir dir;
  std::ofstream(dir.File("broken.png")) << "not an image";
  auto r = RunFloornav(FLOORNAV_EXE,
                       "segment " + dir.File("broken.png") + " --out-dir " + dir.File("o"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("broken.png"));
}

TEST(SegmentCliTest, MissingGroundTruthMaskIsARuntimeFailure) {
  FLOORNAV_REQUIRE_DATA(kHospital);
  floornav::testing::TempDir dir;
  std::filesystem::create_directories(dir.File("masks"));
  auto r = RunFloornav(FLOORNAV_EXE,
                       "segment " + Photo("floor6") + " --score-masks " + dir.File("masks"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("floor6.png"));
}

}  // namespace
}  // namespace floornav::app
