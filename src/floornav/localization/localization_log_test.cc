// Real sensor data: local maps built from a stretch of laser scans of the Intel and ACES logs
// (poses from the SLAM-corrected logs), matched against the maps built from the whole logs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>

#include "floornav/core/testing/test_support.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/localization/testing/localization_testing.h"
#include "floornav/mapping/map_io.h"

namespace floornav::localization {
namespace {

bool Sanitized() { return std::getenv("FLOORNAV_SANITIZED") != nullptr; }

struct LogStats {
  int trials = 0;
  int success = 0;               // kLocalized within 0.15 m and 3 degrees
  int wrong_confident = 0;       // kLocalized but wrong
  int unsure = 0;                // ambiguous or not localized, and not a success
  std::vector<double> errors_m;  // of the localized results
  std::vector<double> errors_deg;
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * (v.size() - 1))];
}

LogStats RunLog(const std::string& log, const std::string& map, int scans_per_map, int step) {
  LogStats stats;
  auto scans = testing::ReadCarmenLog(::floornav::testing::DataPath(log).string());
  EXPECT_TRUE(scans) << scans.error().ToString();
  auto global = mapping::LoadRosMap(::floornav::testing::DataPath(map).string());
  EXPECT_TRUE(global) << global.error().ToString();
  if (!scans || !global) return stats;
  const MapMatcher matcher(*global, PaperProfile());
  for (std::size_t first = 0; first + scans_per_map <= scans->size(); first += step) {
    // The local map is drawn in the frame of the stretch's first laser pose, as a robot
    // starting there with no idea where it is would draw it.
    const Pose2 truth = (*scans)[first].laser_pose;
    const auto local =
        testing::BuildLocalMap(*scans, first, first + scans_per_map, truth, 0.05, 12.0);
    ++stats.trials;
    const auto r = matcher.Match(local);
    if (!r) {
      ADD_FAILURE() << r.error().ToString();
      continue;
    }
    const double err_m = Distance(r->T_global_local.translation(), truth.translation());
    const double err_deg =
        RadToDeg(std::abs(AngleDifference(r->T_global_local.yaw_rad, truth.yaw_rad)));
    const bool correct = err_m <= 0.15 && err_deg <= 3.0;
    if (std::getenv("FLOORNAV_VERBOSE") && !r->candidates.empty()) {
      const Candidate& c = r->candidates.front();
      const double second_agree = r->candidates.size() > 1 ? r->candidates[1].agreement : 0;
      std::printf("  %s %s agree %.2f frac %.2f conf %.2f seg %.1f vote %.1f agree2 %.2f n %d\n",
                  correct ? "RIGHT" : "WRONG", ToString(r->status), c.agreement, c.matched_fraction,
                  r->confidence, c.segment_score, c.angle_vote, second_agree, r->local_angles);
    }
    if (r->status == LocalizationResult::kLocalized) {
      stats.errors_m.push_back(err_m);
      stats.errors_deg.push_back(err_deg);
    }
    if (correct && r->status == LocalizationResult::kLocalized) {
      ++stats.success;
    } else if (r->status == LocalizationResult::kLocalized) {
      ++stats.wrong_confident;
      if (std::getenv("FLOORNAV_VERBOSE"))
        std::printf("  wrong: scan %zu err %.2f m %.1f deg conf %.2f\n", first, err_m, err_deg,
                    r->confidence);
    } else {
      ++stats.unsure;
    }
  }
  std::printf(
      "%s, %d scans per local map: %d trials: success %.1f%%, wrong-and-confident %.1f%%, "
      "ambiguous/not-localized %.1f%%; error of localized results: median %.3f m / %.2f deg, "
      "90%% %.3f m / %.2f deg, max %.2f m / %.1f deg\n",
      log.c_str(), scans_per_map, stats.trials, 100.0 * stats.success / stats.trials,
      100.0 * stats.wrong_confident / stats.trials, 100.0 * stats.unsure / stats.trials,
      Percentile(stats.errors_m, 0.5), Percentile(stats.errors_deg, 0.5),
      Percentile(stats.errors_m, 0.9), Percentile(stats.errors_deg, 0.9),
      Percentile(stats.errors_m, 1.0), Percentile(stats.errors_deg, 1.0));
  return stats;
}

TEST(LocalizationLogTest, CarmenReaderReadsTheCorrectedIntelLog) {
  FLOORNAV_REQUIRE_DATA("logs/corrected/intel-corrected.log.gz");
  auto scans = testing::ReadCarmenLog(
      ::floornav::testing::DataPath("logs/corrected/intel-corrected.log.gz").string());
  ASSERT_TRUE(scans) << scans.error().ToString();
  EXPECT_EQ(scans->size(), 910u);
  EXPECT_EQ(scans->front().ranges_m.size(), 180u);
}

TEST(LocalizationLogTest, MissingLogIsNotFound) {
  auto scans = testing::ReadCarmenLog("/nonexistent/log.gz");
  ASSERT_FALSE(scans);
  EXPECT_EQ(scans.error().code, ErrorCode::kNotFound);
}

TEST(LocalizationLogTest, IntelStretchesLocalizeInTheIntelMap) {
  FLOORNAV_REQUIRE_DATA("logs/corrected/intel-corrected.log.gz");
  FLOORNAV_REQUIRE_DATA("maps/derived_intel/intel.yaml");
  const LogStats s = RunLog("logs/corrected/intel-corrected.log.gz",
                            "maps/derived_intel/intel.yaml", 10, Sanitized() ? 21 : 7);
  ASSERT_GT(s.trials, 0);
  EXPECT_GE(s.success, 0.7 * s.trials);
  EXPECT_LE(s.wrong_confident, 0.03 * s.trials);
}

TEST(LocalizationLogTest, AcesStretchesLocalizeInTheAcesMap) {
  FLOORNAV_REQUIRE_DATA("logs/corrected/aces-corrected.log.gz");
  FLOORNAV_REQUIRE_DATA("maps/derived_aces/aces.yaml");
  const LogStats s = RunLog("logs/corrected/aces-corrected.log.gz", "maps/derived_aces/aces.yaml",
                            10, 4);  // all trials under the sanitizers too
  ASSERT_GT(s.trials, 0);
  EXPECT_GE(s.success, 0.55 * s.trials);
  EXPECT_LE(s.wrong_confident, 0.04 * s.trials);
}

}  // namespace
}  // namespace floornav::localization
