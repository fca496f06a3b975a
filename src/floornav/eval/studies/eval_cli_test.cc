// `floornav eval --suite quick` through the executable: both splits and every study appear in
// results.json, and results.md is the table.
#include <gtest/gtest.h>

#include <filesystem>

#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::app {
namespace {

TEST(EvalCliTest, QuickSuiteWritesBothSplitsAndEveryStudy) {
  FLOORNAV_REQUIRE_DATA("vision/hospital-floor");
  const auto out = std::filesystem::temp_directory_path() / "floornav_eval_cli_test";
  std::filesystem::remove_all(out);
  const auto r = testing::RunFloornav(FLOORNAV_EXE,
                                      "eval --suite quick --out '" + out.string() + "' --data '" +
                                          floornav::testing::SharedDataDir().string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("eval: "), std::string::npos) << "progress on stderr";
  const auto j = testing::ReadJson((out / "results.json").string());
  EXPECT_EQ(j["suite"], "quick");
  EXPECT_EQ(j["splits"], (nlohmann::json{"tune", "validation"}));
  for (const char* study :
       {"vision", "planning", "acceptance", "localization", "mission", "exploration"}) {
    for (const char* split : {"tune", "validation"}) {
      ASSERT_TRUE(j["studies"].contains(study)) << study;
      ASSERT_TRUE(j["studies"][study].contains(split)) << study << " " << split;
      EXPECT_FALSE(j["studies"][study][split].empty()) << study << " " << split;
    }
  }
  // The real laser logs: each log's rows on both splits, with the same conditions, for both
  // kinds of local map.
  for (const char* split : {"tune", "validation"}) {
    int odometry_rows = 0, scan_matched_rows = 0;
    for (const auto& m : j["studies"]["localization"][split]) {
      if (m["metric"] != "log stretches right") continue;
      const std::string c = m["conditions"];
      const bool odometry =
          c.find("raw odometry local maps, corrected-log map") != std::string::npos;
      const bool scan_matched =
          c.find("scan-matched local maps from the raw log, corrected-log map") !=
          std::string::npos;
      EXPECT_TRUE(odometry || scan_matched) << c;
      odometry_rows += odometry;
      scan_matched_rows += scan_matched;
    }
    EXPECT_EQ(odometry_rows, 4) << split << ": intel and aces, two profiles";
    EXPECT_EQ(scan_matched_rows, 4) << split << ": intel and aces, two profiles";
  }
  ASSERT_TRUE(j["studies"].contains("calibration"));
  EXPECT_FALSE(j["studies"]["calibration"]["once"].empty());        // the real photos
  EXPECT_FALSE(j["studies"]["calibration"]["validation"].empty());  // in the simulator
  const std::string md = testing::ReadTextFile((out / "results.md").string());
  EXPECT_NE(md.find("| study | metric | conditions | tune | validation |"), std::string::npos);
  EXPECT_NE(md.find("true-pose starts, fresh map per goal, exact camera"), std::string::npos);
  std::filesystem::remove_all(out);
}

// A study re-run with --merge replaces only its rows; --from merges another run's table.
TEST(EvalCliTest, MergeKeepsTheOtherStudiesAndTheirCommit) {
  FLOORNAV_REQUIRE_DATA("vision/hospital-floor");
  const auto out = std::filesystem::temp_directory_path() / "floornav_eval_merge_test";
  std::filesystem::remove_all(out);
  const std::string data = " --data '" + floornav::testing::SharedDataDir().string() + "'";
  const std::string a = (out / "a").string(), b = (out / "b").string();
  auto run = [&](const std::string& args) {
    return testing::RunFloornav(FLOORNAV_EXE, args + data);
  };
  ASSERT_EQ(run("eval --suite quick --study vision --commit aaa --out '" + a + "'").exit_code, 0);
  ASSERT_EQ(run("eval --suite quick --study calibration --commit bbb --out '" + b + "'").exit_code,
            0);
  // Merging needs a table of the same suite.
  EXPECT_EQ(run("eval --suite full --study calibration --merge --out '" + a + "'").exit_code, 2);
  const auto r =
      run("eval --suite quick --merge --from '" + b + "/results.json' --out '" + a + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = testing::ReadJson(a + "/results.json");
  EXPECT_TRUE(j["studies"].contains("vision"));
  EXPECT_TRUE(j["studies"].contains("calibration"));
  EXPECT_EQ(j["provenance"]["commit"], "bbb");
  EXPECT_EQ(j["provenance"]["study_commits"]["vision"], "aaa");
  const std::string md = testing::ReadTextFile(a + "/results.md");
  EXPECT_NE(md.find("from commit `bbb` (vision: `aaa`)"), std::string::npos) << md;
  std::filesystem::remove_all(out);
}

}  // namespace
}  // namespace floornav::app
