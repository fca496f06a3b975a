#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"
#include "floornav/localization/testing/localization_testing.h"
#include "floornav/mapping/map_io.h"

namespace floornav::app {
namespace {

using ::testing::HasSubstr;
using testing::RunFloornav;

const char* kIntel = "maps/derived_intel/intel.yaml";

// Writes a window of the Intel map, placed at `truth`, as a ROS map; returns its YAML path.
std::string WriteWindow(const floornav::testing::TempDir& dir, const Pose2& truth, double size_m) {
  auto global = mapping::LoadRosMap(floornav::testing::DataPath(kIntel).string());
  EXPECT_TRUE(global);
  const auto local = localization::testing::CutWindow(*global, truth, size_m);
  const std::string path = dir.File("local.yaml");
  EXPECT_TRUE(mapping::SaveRosMap(local, path));
  return path;
}

TEST(LocalizeCliTest, PrintsThePoseOfAWindowCutFromTheMap) {
  FLOORNAV_REQUIRE_DATA(kIntel);
  floornav::testing::TempDir dir;
  const Pose2 truth{-1.0, 0.5, 0.6};
  const std::string local = WriteWindow(dir, truth, 10.0);
  const std::string map = floornav::testing::DataPath(kIntel).string();
  auto r = RunFloornav(FLOORNAV_EXE, "localize --json --map " + map + " --local " + local +
                                         " --picture " + dir.File("match.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "localized");
  // SaveRosMap keeps the window's origin, so the local frame is the window's frame.
  EXPECT_NEAR(j["pose"]["x"].get<double>(), truth.x, 0.15);
  EXPECT_NEAR(j["pose"]["y"].get<double>(), truth.y, 0.15);
  EXPECT_NEAR(j["pose"]["yaw_deg"].get<double>(), RadToDeg(truth.yaw_rad), 3.0);
  EXPECT_GT(j["confidence"].get<double>(), 0.0);
  EXPECT_FALSE(j["candidates"].empty());
  EXPECT_TRUE(j["time_ms"].contains("match"));
  EXPECT_TRUE(std::ifstream(dir.File("match.png")).good());
}

TEST(LocalizeCliTest, TextOutputNamesPoseStatusAndTime) {
  FLOORNAV_REQUIRE_DATA(kIntel);
  floornav::testing::TempDir dir;
  const std::string local = WriteWindow(dir, {-1.0, 0.5, 0.6}, 10.0);
  auto r =
      RunFloornav(FLOORNAV_EXE, "localize --map " + floornav::testing::DataPath(kIntel).string() +
                                    " --local " + local);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("pose of the local map in the global map"));
  EXPECT_THAT(r.out, HasSubstr("confidence"));
  EXPECT_THAT(r.out, HasSubstr("candidates"));
  EXPECT_THAT(r.out, HasSubstr("match"));
}

TEST(LocalizeCliTest, PaperProfileIsSelectableAndNamedInTheOutput) {
  FLOORNAV_REQUIRE_DATA(kIntel);
  floornav::testing::TempDir dir;
  const Pose2 truth{-1.0, 0.5, 0.6};
  const std::string local = WriteWindow(dir, truth, 10.0);
  const std::string map = floornav::testing::DataPath(kIntel).string();
  for (const std::string profile : {"paper", "likelihood"}) {
    auto r = RunFloornav(FLOORNAV_EXE, "localize --json --profile " + profile + " --map " + map +
                                           " --local " + local);
    ASSERT_EQ(r.exit_code, 0) << profile << r.err << r.out;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["profile"], profile);
    EXPECT_EQ(j["status"], "localized") << profile;
    EXPECT_NEAR(j["pose"]["x"].get<double>(), truth.x, 0.15) << profile;
    EXPECT_NEAR(j["pose"]["yaw_deg"].get<double>(), RadToDeg(truth.yaw_rad), 3.0) << profile;
  }
}

TEST(LocalizeCliTest, UnknownProfileIsAUsageError) {
  FLOORNAV_REQUIRE_DATA(kIntel);
  auto r = RunFloornav(FLOORNAV_EXE, "localize --profile fast --map " +
                                         floornav::testing::DataPath(kIntel).string() +
                                         " --local x.yaml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("profile"));
}

TEST(LocalizeCliTest, MissingFlagIsAUsageError) {
  auto r = RunFloornav(FLOORNAV_EXE, "localize --map x.yaml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--local"));
}

TEST(LocalizeCliTest, MalformedLocalMapIsARuntimeErrorNamingTheFile) {
  FLOORNAV_REQUIRE_DATA(kIntel);
  floornav::testing::TempDir dir;
  std::ofstream(dir.File("bad.yaml")) << "image: [\nresolution: nope\n";
  auto r =
      RunFloornav(FLOORNAV_EXE, "localize --map " + floornav::testing::DataPath(kIntel).string() +
                                    " --local " + dir.File("bad.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("bad.yaml"));
}

TEST(LocalizeCliTest, LocalMapWithoutCornersIsNotLocalized) {
  FLOORNAV_REQUIRE_DATA(kIntel);
  floornav::testing::TempDir dir;
  mapping::OccupancyGrid empty(mapping::GridGeometry{60, 60, 0.05, {0, 0}},
                               mapping::CellState::kFree);
  ASSERT_TRUE(mapping::SaveRosMap(empty, dir.File("free.yaml")));
  auto r =
      RunFloornav(FLOORNAV_EXE, "localize --map " + floornav::testing::DataPath(kIntel).string() +
                                    " --local " + dir.File("free.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("not localized"));
  EXPECT_THAT(r.out, HasSubstr("not_localized"));
}

TEST(LocalizeCliTest, VeryDifferentResolutionIsRefusedClearly) {
  FLOORNAV_REQUIRE_DATA(kIntel);
  floornav::testing::TempDir dir;
  mapping::OccupancyGrid coarse(mapping::GridGeometry{20, 20, 0.5, {0, 0}},
                                mapping::CellState::kFree);
  ASSERT_TRUE(mapping::SaveRosMap(coarse, dir.File("coarse.yaml")));
  auto r =
      RunFloornav(FLOORNAV_EXE, "localize --map " + floornav::testing::DataPath(kIntel).string() +
                                    " --local " + dir.File("coarse.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("resolution"));
}

}  // namespace
}  // namespace floornav::app
