// The demo's kidnapping end to end (`make demo`: office, room_se then room_sw, seed 1): after
// the first goal and the room survey the robot is carried inside the room, relocalizes against
// the map it built and reaches the second goal, without collisions. Checked against the
// ground truth in report.json: a localization is never accepted more than 1 m off. And the
// map a mission leaves, given to the next (`mission --map`).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::app {
namespace {

TEST(MissionRelocalizationCliTest, DemoRobotRelocalizesInTheRoomAndReachesTheSecondGoal) {
  if (std::getenv("FLOORNAV_SANITIZED"))
    GTEST_SKIP() << "a 300 s simulated mission: too slow under the sanitizers";
  floornav::testing::TempDir dir;
  const std::string out = dir.File("demo");
  auto r = testing::RunFloornav(
      FLOORNAV_EXE,
      "mission --world office --goal room_se --second-goal room_sw --kidnap-spot known "
      "--seed 1 --no-progress --out " +
          out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json report = testing::ReadJson(out + "/report.json");
  ASSERT_FALSE(report["kidnap_pose"].is_null()) << report.dump(2);
  EXPECT_EQ(report["total_collisions"].get<int>(), 0);
  const nlohmann::json* kidnapped = nullptr;
  for (const auto& p : report["phases"])
    if (p["name"] == "kidnapped") kidnapped = &p;
  ASSERT_NE(kidnapped, nullptr);
  ASSERT_FALSE((*kidnapped)["localization_error_m"].is_null()) << (*kidnapped)["status"];
  EXPECT_LT((*kidnapped)["localization_error_m"].get<double>(), 1.0);
  EXPECT_LT((*kidnapped)["localization_yaw_error_rad"].get<double>(), 0.2);
  EXPECT_TRUE((*kidnapped)["reached"].get<bool>()) << (*kidnapped)["status"];
  EXPECT_LT((*kidnapped)["goal_error_m"].get<double>(), 0.5);
}

// The map one mission leaves is the map the next one uses (`mission --map`): a first mission
// maps the way to room_se; the second has that map as its reference from the start, is
// kidnapped to a place the map knows, relocalizes in it and reaches room_sw.
TEST(MissionRelocalizationCliTest, TheMapOfOneMissionIsTheReferenceOfTheNext) {
  if (std::getenv("FLOORNAV_SANITIZED"))
    GTEST_SKIP() << "two simulated missions: too slow under the sanitizers";
  floornav::testing::TempDir dir;
  auto first = testing::RunFloornav(
      FLOORNAV_EXE,
      "mission --world office --goal room_se --second-goal room_sw --kidnap-spot known "
      "--seed 1 --no-progress --out " +
          dir.File("first"));
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const std::string map = dir.File("first/map.yaml");
  auto r = testing::RunFloornav(
      FLOORNAV_EXE,
      "mission --world office --goal room_se --second-goal room_sw --kidnap-spot known "
      "--seed 1 --no-progress --map " +
          map + " --out " + dir.File("second"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json report = testing::ReadJson(dir.File("second/report.json"));
  EXPECT_NE(report["notes"].dump().find("the navigator had the map " + map), std::string::npos)
      << report["notes"];
  EXPECT_NE(report["notes"].dump().find("the given map knows"), std::string::npos);
  EXPECT_EQ(report["total_collisions"].get<int>(), 0);
  const nlohmann::json* kidnapped = nullptr;
  for (const auto& p : report["phases"])
    if (p["name"] == "kidnapped") kidnapped = &p;
  ASSERT_NE(kidnapped, nullptr) << report.dump(2);
  ASSERT_FALSE((*kidnapped)["localization_error_m"].is_null()) << (*kidnapped)["status"];
  EXPECT_LT((*kidnapped)["localization_error_m"].get<double>(), 0.5);
  EXPECT_TRUE((*kidnapped)["reached"].get<bool>()) << (*kidnapped)["status"];
  EXPECT_LT((*kidnapped)["goal_error_m"].get<double>(), 0.5);

  // A map that is not there: exit 1, naming the flag and the file, no output.
  auto missing = testing::RunFloornav(FLOORNAV_EXE,
                                      "mission --world office --goal room_se --no-progress --map " +
                                          dir.File("none.yaml") + " --out " + dir.File("third"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("--map"), std::string::npos) << missing.err;
  EXPECT_NE(missing.err.find(dir.File("none.yaml")), std::string::npos) << missing.err;
  EXPECT_FALSE(std::filesystem::exists(dir.File("third/report.json")));
}

// The whole mission in a validation building (eval/splits.yaml: uos_avz5floor, seed 1000, as
// the mission study of `floornav eval` runs it; its random goals): the robot calibrates, reaches
// its first goal, is carried to a place the built map knows, relocalizes within 0.5 m and reaches
// the second goal, without a collision.
TEST(MissionRelocalizationCliTest, AMissionInAValidationBuildingRelocalizesAndReachesBothGoals) {
  constexpr const char* kMap = "maps/uos_avz5floor/avz5floor_open.yaml";
  FLOORNAV_REQUIRE_DATA(kMap);
  if (std::getenv("FLOORNAV_SANITIZED"))
    GTEST_SKIP() << "a simulated mission in a building: too slow under the sanitizers";
  floornav::testing::TempDir dir;
  const std::string out = dir.File("uos");
  auto r = testing::RunFloornav(FLOORNAV_EXE,
                                "mission --world " + floornav::testing::DataPath(kMap).string() +
                                    " --seed 1000 --kidnap-spot known --no-progress --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json report = testing::ReadJson(out + "/report.json");
  EXPECT_EQ(report["total_collisions"].get<int>(), 0);
  EXPECT_EQ(report["camera_source"].get<std::string>().rfind("calibrated", 0), 0u);
  const nlohmann::json* first = nullptr;
  const nlohmann::json* kidnapped = nullptr;
  for (const auto& p : report["phases"]) {
    if (p["name"] == "goto") first = &p;
    if (p["name"] == "kidnapped") kidnapped = &p;
  }
  ASSERT_NE(first, nullptr);
  EXPECT_TRUE((*first)["reached"].get<bool>()) << (*first)["status"];
  ASSERT_NE(kidnapped, nullptr) << report.dump(2);
  ASSERT_FALSE((*kidnapped)["localization_error_m"].is_null()) << (*kidnapped)["status"];
  EXPECT_LT((*kidnapped)["localization_error_m"].get<double>(), 0.5);
  EXPECT_TRUE((*kidnapped)["reached"].get<bool>()) << (*kidnapped)["status"];
}

}  // namespace
}  // namespace floornav::app
