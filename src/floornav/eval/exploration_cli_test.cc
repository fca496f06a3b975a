// `floornav mission --explore` end to end on a validation building (eval/splits.yaml): the
// frontier strategy maps the reachable floor against the truth, without a collision, and the
// report's coverage series and picture say so. The world is bounded to its map (its unknown
// space is solid), so the reachable floor is the building's.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "floornav/app/config.h"
#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"
#include "floornav/eval/studies/exploration_study.h"

namespace floornav::eval {
namespace {

using app::testing::ReadJson;
using app::testing::RunFloornav;

constexpr const char* kWorld = "strands_g4s";                 // a validation world
constexpr const char* kMap = "maps/strands_g4s/g4s_y2.yaml";  // its map

// The exploration study's limit for this world, from its reachable floor under the default
// configuration, so that the run is the study's strands_g4s row of docs/results.md.
double StudyLimitS() {
  auto config = app::LoadFloornavConfig(std::nullopt, {});
  EXPECT_TRUE(config.has_value()) << config.error().message;
  if (!config) return 0.0;
  auto area = studies::ReachableAreaM2(floornav::testing::DataPath(kMap).string(),
                                       app::MakeRunConfig(*config));
  EXPECT_TRUE(area.has_value()) << area.error().message;
  return area ? studies::ExplorationLimitS(kWorld, *area) : 0.0;
}

bool Sanitized() { return std::getenv("FLOORNAV_SANITIZED") != nullptr; }

// Explores the validation building for timeout_s simulated seconds (seed 1000, a validation
// seed) and returns the report's exploration section after checking what every run must hold.
nlohmann::json Explore(double timeout_s) {
  floornav::testing::TempDir dir;
  const std::string out = dir.File("explore");
  // fmt's "{}" is the shortest text that reads back as the same double: the study's limit.
  auto r = RunFloornav(FLOORNAV_EXE,
                       "mission --no-progress --explore --no-kidnap --seed 1000 "
                       "--exact-camera-fallback " +
                           std::string("--world ") + floornav::testing::DataPath(kMap).string() +
                           " --timeout " + fmt::format("{}", timeout_s) + " --out " + out);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(out + "/coverage.png"));
  const nlohmann::json report = ReadJson(out + "/report.json");
  EXPECT_TRUE(report.contains("exploration")) << report.dump(2);
  if (!report.contains("exploration")) return {};
  const nlohmann::json& e = report["exploration"];
  EXPECT_EQ(e["strategy"], "frontier");
  EXPECT_EQ(report["total_collisions"].get<int>(), 0);
  // The series grows with time and ends with the final figures.
  const auto& series = e["series"];
  EXPECT_GE(series.size(), 2u);
  for (std::size_t i = 1; i < series.size(); ++i)
    EXPECT_GE(series[i]["time_s"].get<double>(), series[i - 1]["time_s"].get<double>());
  EXPECT_NEAR(series.back()["coverage"].get<double>(), e["coverage"].get<double>(), 1e-9);
  const double reachable = e["reachable_m2"].get<double>();
  const double mapped = e["mapped_m2"].get<double>();
  // The building's reachable floor (about 230 m2), not the space outside its map.
  EXPECT_GT(reachable, 200.0);
  EXPECT_LT(reachable, 260.0);
  EXPECT_NEAR(e["coverage"].get<double>(), mapped / reachable, 1e-6);
  return e;
}

// The default suite's case: the first simulated minute.
TEST(ExplorationCliTest, TheFrontierStrategyStartsMappingAValidationBuilding) {
  FLOORNAV_REQUIRE_DATA(kMap);
  const nlohmann::json e = Explore(Sanitized() ? 20 : 60);
  if (Sanitized() || e.is_null()) return;
  // 4 points under this run's coverage on the build that set the threshold, so that a
  // regression of 5 points fails.
  EXPECT_GT(e["coverage"].get<double>(), 0.144);
  EXPECT_GT(e["distance_m"].get<double>(), 5.0);
}

// The exploration study's run of this world: its figures are docs/results.md's.
TEST(ExplorationCliTest, TheFrontierStrategyMapsAValidationBuilding) {
  FLOORNAV_REQUIRE_DATA(kMap);
  const nlohmann::json e = Explore(Sanitized() ? 30 : StudyLimitS());
  if (Sanitized() || e.is_null()) return;
  // 4 points under the coverage docs/results.md reports for this world, so that a regression
  // of 5 points fails.
  EXPECT_GT(e["coverage"].get<double>(), 0.406);
  EXPECT_GT(e["distance_m"].get<double>(), 50.0);
  EXPECT_LT(e["distance_per_m2"].get<double>(), 1.5);
}

// As a real robot, a mission whose calibration fails stops with that error (this building's
// square lacks contrast for the simulated calibration) unless it is told to use the exact camera.
TEST(ExplorationCliTest, AFailedCalibrationEndsTheMissionWithoutTheFallback) {
  FLOORNAV_REQUIRE_DATA(kMap);
  floornav::testing::TempDir dir;
  const std::string out = dir.File("explore");
  auto r = RunFloornav(FLOORNAV_EXE,
                       "mission --no-progress --explore --no-kidnap --seed 1000 "
                       "--timeout 5 --world " +
                           floornav::testing::DataPath(kMap).string() + " --out " + out);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("calibration in the simulator failed"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--exact-camera-fallback"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out + "/report.json"));
}

}  // namespace
}  // namespace floornav::eval
