// Accuracy on real building maps: windows cut out, moved, degraded, and found again.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <random>

#include "floornav/core/testing/test_support.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/localization/testing/localization_testing.h"
#include "floornav/mapping/map_io.h"

namespace floornav::localization {
namespace {

using mapping::CellState;
using mapping::OccupancyGrid;

bool Sanitized() { return std::getenv("FLOORNAV_SANITIZED") != nullptr; }

struct Rates {
  int trials = 0;   // windows with >= 3 distinct corners
  int success = 0;  // within 0.15 m and 3 degrees (any status but kNotLocalized)
  int wrong_confident = 0;
  int ambiguous = 0;  // kAmbiguous or kNotLocalized, wrong or not
  int skipped = 0;    // windows with fewer than 3 corners
};

// Random windows whose centre lies in free space of the map.
Rates RunWindows(const std::string& map, int trials, std::uint32_t seed) {
  auto global = mapping::LoadRosMap(::floornav::testing::DataPath(map).string());
  EXPECT_TRUE(global) << global.error().ToString();
  Rates rates;
  if (!global) return rates;
  const MapMatcher matcher(*global, PaperProfile());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(
      global->geometry().origin.x, global->geometry().origin.x + global->geometry().width_m());
  std::uniform_real_distribution<double> uy(
      global->geometry().origin.y, global->geometry().origin.y + global->geometry().height_m());
  std::uniform_real_distribution<double> uyaw(-kPi, kPi);
  std::uniform_real_distribution<double> usize(6.0, 12.0);
  int attempts = 0;
  while (rates.trials < trials && attempts < 50 * trials) {
    ++attempts;
    const Pose2 truth{ux(rng), uy(rng), uyaw(rng)};
    if (global->StateAt(truth.translation()) != CellState::kFree) continue;
    const double size = usize(rng);
    OccupancyGrid local = testing::CutWindow(*global, truth, size);
    if (testing::CountDistinctCorners(local) < 3) {
      ++rates.skipped;
      continue;
    }
    testing::Degrade(local, testing::Degradation{}, rng);
    ++rates.trials;
    const auto result = matcher.Match(local);
    if (!result) {
      ADD_FAILURE() << result.error().ToString();
      continue;
    }
    const Pose2& est = result->T_global_local;
    const double err_m = Distance(est.translation(), truth.translation());
    const double err_deg = RadToDeg(std::abs(AngleDifference(est.yaw_rad, truth.yaw_rad)));
    const bool correct = err_m <= 0.15 && err_deg <= 3.0;
    const bool localized = result->status == LocalizationResult::kLocalized;
    if (std::getenv("FLOORNAV_VERBOSE") && !result->candidates.empty()) {
      const Candidate& c = result->candidates.front();
      std::printf("  %s %s agree %.2f frac %.2f conf %.2f seg %.1f vote %.1f\n",
                  correct ? "RIGHT" : "WRONG", ToString(result->status), c.agreement,
                  c.matched_fraction, result->confidence, c.segment_score, c.angle_vote);
    }
    if (correct && result->status == LocalizationResult::kLocalized) {
      ++rates.success;
    } else if (localized) {
      ++rates.wrong_confident;
      std::printf("  wrong: %s truth (%.2f %.2f %.1f) est (%.2f %.2f %.1f) size %.1f conf %.2f\n",
                  map.c_str(), truth.x, truth.y, RadToDeg(truth.yaw_rad), est.x, est.y,
                  RadToDeg(est.yaw_rad), size, result->confidence);
    } else {
      ++rates.ambiguous;
      if (std::getenv("FLOORNAV_VERBOSE"))
        std::printf("  unsure: %s truth (%.2f %.2f %.1f) size %.1f err %.2f m %.1f deg: %s\n",
                    map.c_str(), truth.x, truth.y, RadToDeg(truth.yaw_rad), size, err_m, err_deg,
                    result->reason.c_str());
    }
  }
  std::printf(
      "%s: %d trials (%d windows with < 3 corners skipped): success %.1f%%, "
      "wrong-and-confident %.1f%%, ambiguous/not-localized %.1f%%\n",
      map.c_str(), rates.trials, rates.skipped, 100.0 * rates.success / rates.trials,
      100.0 * rates.wrong_confident / rates.trials, 100.0 * rates.ambiguous / rates.trials);
  return rates;
}

void ExpectRates(const Rates& r, double min_success = 0.95) {
  ASSERT_GT(r.trials, 0);
  EXPECT_GE(r.success, min_success * r.trials);
  EXPECT_LE(r.wrong_confident, r.ambiguous + 1);
}

TEST(LocalizationAccuracyTest, IntelWindows) {
  FLOORNAV_REQUIRE_DATA("maps/derived_intel/intel.yaml");
  ExpectRates(RunWindows("maps/derived_intel/intel.yaml", Sanitized() ? 20 : 60, 11));
}

// ACES keeps all its trials under the sanitizers too: with few corners per window, a small
// sample would make the 95% threshold a coin toss.
TEST(LocalizationAccuracyTest, AcesWindows) {
  FLOORNAV_REQUIRE_DATA("maps/derived_aces/aces.yaml");
  ExpectRates(RunWindows("maps/derived_aces/aces.yaml", 60, 12));
}

TEST(LocalizationAccuracyTest, WillowGarageWindows) {
  FLOORNAV_REQUIRE_DATA("maps/willow_garage/willow-full-0.05.yaml");
  ExpectRates(RunWindows("maps/willow_garage/willow-full-0.05.yaml", Sanitized() ? 20 : 60, 13));
}

}  // namespace
}  // namespace floornav::localization
