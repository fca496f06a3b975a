// `floornav mission --explore` end to end on a validation building (eval/splits.yaml): the
// frontier strategy maps the reachable floor against the truth, without a collision, and the
// report's coverage series and picture say so.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::eval {
namespace {

using app::testing::ReadJson;
using app::testing::RunFloornav;

bool Sanitized() { return std::getenv("FLOORNAV_SANITIZED") != nullptr; }

TEST(ExplorationCliTest, TheFrontierStrategyMapsAValidationBuildingWithoutCollisions) {
  constexpr const char* kMap = "maps/strands_g4s/g4s_y2.yaml";  // a validation world
  FLOORNAV_REQUIRE_DATA(kMap);
  floornav::testing::TempDir dir;
  const std::string out = dir.File("explore");
  const double timeout_s = Sanitized() ? 30 : 180;
  auto r = RunFloornav(FLOORNAV_EXE,
                       "mission --no-progress --explore --no-kidnap --seed 1000 " +
                           std::string("--world ") + floornav::testing::DataPath(kMap).string() +
                           " --timeout " + std::to_string(timeout_s) + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(out + "/coverage.png"));
  const nlohmann::json report = ReadJson(out + "/report.json");
  ASSERT_TRUE(report.contains("exploration")) << report.dump(2);
  const nlohmann::json& e = report["exploration"];
  EXPECT_EQ(e["strategy"], "frontier");
  EXPECT_EQ(report["total_collisions"].get<int>(), 0);
  // The series grows with time and ends with the final figures.
  const auto& series = e["series"];
  ASSERT_GE(series.size(), 2u);
  for (std::size_t i = 1; i < series.size(); ++i)
    EXPECT_GE(series[i]["time_s"].get<double>(), series[i - 1]["time_s"].get<double>());
  EXPECT_NEAR(series.back()["coverage"].get<double>(), e["coverage"].get<double>(), 1e-9);
  const double reachable = e["reachable_m2"].get<double>();
  const double mapped = e["mapped_m2"].get<double>();
  EXPECT_GT(reachable, 100.0);
  EXPECT_NEAR(e["coverage"].get<double>(), mapped / reachable, 1e-6);
  if (Sanitized()) return;
  // The robot maps the floor on its way instead of calling a metre of it complete: a quarter
  // of this building within 3 minutes, at less than 1.2 m driven per m2 mapped.
  EXPECT_GT(e["coverage"].get<double>(), 0.25);
  EXPECT_GT(e["distance_m"].get<double>(), 20.0);
  EXPECT_LT(e["distance_per_m2"].get<double>(), 1.2);
}

}  // namespace
}  // namespace floornav::eval
