// The results table's JSON read back, and a study re-run merged into an earlier table.
#include "floornav/eval/studies/suite.h"

#include <gtest/gtest.h>

namespace floornav::eval::studies {
namespace {

SuiteResults Earlier() {
  SuiteResults r;
  r.suite = "full";
  r.splits = {"tune", "validation"};
  r.measurements = {{"tune", {"vision", "floor IoU", "default", 0.6, 35}},
                    {"validation", {"vision", "floor IoU", "default", 0.64, 30}},
                    {"once", {"calibration", "rms ratio", "boards", 1.01, 12}},
                    {"tune", {"mission", "first goal reached", "office", 0.8, 5}},
                    {"validation", {"mission", "first goal reached", "office", 0.6, 5}}};
  r.timings = {{"vision", "tune", 1.5}, {"calibration", "once", 2.0}, {"mission", "tune", 60.0}};
  return r;
}

TEST(SuiteTest, TheJsonReadsBackToTheSameTable) {
  const SuiteResults r = Earlier();
  const Provenance p{"abc1234", "eval/splits.yaml", "../shared/data"};
  auto back = FromJson(ToJson(r, p));
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(back->provenance.commit, "abc1234");
  EXPECT_EQ(back->results.suite, "full");
  EXPECT_EQ(back->results.measurements.size(), r.measurements.size());
  EXPECT_EQ(ToMarkdown(back->results, back->provenance), ToMarkdown(r, p));
}

TEST(SuiteTest, AMalformedResultsFileIsAParseErrorNamingTheField) {
  nlohmann::json j = ToJson(Earlier(), {"abc1234", "s", "d"});
  j["rows"][0].erase("metric");
  auto back = FromJson(j);
  ASSERT_FALSE(back);
  EXPECT_EQ(back.error().code, ErrorCode::kParse);
  EXPECT_NE(back.error().message.find("metric"), std::string::npos) << back.error().message;
}

TEST(SuiteTest, ARerunStudyReplacesItsRowsAndTheOthersKeepTheirCommit) {
  const StoredResults earlier{Earlier(), {"abc1234", "s", "d"}};
  SuiteResults fresh;
  fresh.suite = "full";
  fresh.splits = {"tune", "validation"};
  fresh.measurements = {{"tune", {"mission", "first goal reached", "office", 1.0, 5}},
                        {"validation", {"mission", "first goal reached", "office", 0.9, 5}}};
  fresh.timings = {{"mission", "tune", 50.0}};
  auto merged = MergeResults(earlier, fresh, "def5678");
  ASSERT_TRUE(merged) << merged.error().ToString();
  const SuiteResults& r = merged->results;
  ASSERT_EQ(r.measurements.size(), 5u);
  // Vision and calibration kept, mission replaced, in the suite's study order.
  EXPECT_EQ(r.measurements[0].m.study, "vision");
  EXPECT_EQ(r.measurements[2].m.study, "calibration");
  EXPECT_EQ(r.measurements[3].m.value, 1.0);
  EXPECT_EQ(r.measurements[4].m.value, 0.9);
  EXPECT_EQ(r.measured_at.at("vision"), "abc1234");
  EXPECT_EQ(r.measured_at.at("mission"), "def5678");
  EXPECT_EQ(merged->provenance.commit, "def5678");
  const std::string md = ToMarkdown(r, merged->provenance);
  EXPECT_NE(md.find("from commit `def5678` (calibration: `abc1234`, vision: `abc1234`)"),
            std::string::npos)
      << md;
  // The round trip keeps the per-study commits.
  auto back = FromJson(ToJson(r, merged->provenance));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->results.measured_at, r.measured_at);
}

TEST(SuiteTest, AQuickStudyIsNotMergedIntoAFullTable) {
  const StoredResults earlier{Earlier(), {"abc1234", "s", "d"}};
  SuiteResults fresh;
  fresh.suite = "quick";
  fresh.splits = {"tune", "validation"};
  auto merged = MergeResults(earlier, fresh, "def5678");
  ASSERT_FALSE(merged);
  EXPECT_EQ(merged.error().code, ErrorCode::kUsage);
  fresh.suite = "full";
  fresh.splits = {"validation"};
  EXPECT_FALSE(MergeResults(earlier, fresh, "def5678"));
}

TEST(SuiteTest, EachStudysSectionListsTheFiguresOfBothSplitsFirst) {
  SuiteResults r;
  r.suite = "full";
  r.splits = {"tune", "validation"};
  r.measurements = {
      {"tune", {"mission", "first goal reached", "office", 0.8, 5}},
      {"tune", {"mission", "first goal reached", "the split's worlds", 0.7, 20}},
      {"validation", {"mission", "first goal reached", "the split's worlds", 0.6, 15}},
      {"tune", {"vision", "floor IoU", "default", 0.6, 35}}};
  const std::string md = ToMarkdown(r, {"abc1234", "s", "d"});
  const auto mission = md.find("## mission");
  const auto paired = md.find("| the split's worlds |");
  const auto single = md.find("| office |");
  const auto vision = md.find("## vision");
  ASSERT_NE(mission, std::string::npos) << md;
  EXPECT_LT(mission, paired);
  EXPECT_LT(paired, single);
  EXPECT_LT(single, vision);
}

}  // namespace
}  // namespace floornav::eval::studies
