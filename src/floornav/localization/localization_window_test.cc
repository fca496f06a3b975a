// Map windows (testing/window_trials.h) matched back with the likelihood profile: a
// fixed-seed subset of localization_window_study, on the tune and the validation maps of
// eval/splits.yaml. The thresholds sit a few points under the subset's measured figures, so a
// drop of 5 points fails.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "floornav/core/testing/test_support.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/localization/testing/window_trials.h"
#include "floornav/mapping/map_io.h"

namespace floornav::localization {
namespace {

struct Tally {
  int trials = 0, right = 0, wrong = 0;
};

// `windows` windows of each map (seeded by map), default options.
Tally RunMaps(const std::vector<std::string>& maps, int windows) {
  Tally t;
  for (std::size_t m = 0; m < maps.size(); ++m) {
    auto global = mapping::LoadRosMap(::floornav::testing::DataPath(maps[m]).string());
    EXPECT_TRUE(global) << maps[m];
    if (!global) continue;
    const MapMatcher matcher(*global, LikelihoodProfile());
    std::mt19937 rng(static_cast<unsigned>(17 + m));
    for (int w = 0; w < windows; ++w) {
      const auto trial = testing::MakeWindowTrial(*global, {}, rng);
      auto r = matcher.Match(trial.local);
      EXPECT_TRUE(r) << r.error().ToString();
      if (!r) continue;
      const auto out = testing::Classify(*r, trial.T_global_local);
      ++t.trials;
      t.right += out.right;
      t.wrong += out.wrong;
      if (out.wrong)
        ADD_FAILURE() << maps[m] << " window " << w << ": confidently wrong by " << out.error_m
                      << " m, " << out.error_deg << " deg";
    }
  }
  return t;
}

// One window below the count the study measures (docs/localization.md), and no wrong answer:
// losing two windows (more than 5 points) fails.
constexpr int kRightValidation = 33;

const std::vector<std::string> kValidation = {
    "maps/jsk_eng6_3f/eng6-3f-0.05.yaml",
    "maps/uos_avz5floor/avz5floor_open.yaml",
    "maps/strands_g4s/g4s_y2.yaml",
    "maps/derived_fhw/fhw.yaml",
    "maps/derived_acapulco/acapulco.yaml",
    "maps/derived_infinite_corridor/infinite_corridor.yaml",
    "maps/aws_small_house/small_house.yaml",
    "maps/aws_small_warehouse/small_warehouse.yaml",
    "maps/nav2_depot/depot.yaml",
};

TEST(LocalizationWindowTest, ValidationMapsWindowsAreRightAndNeverConfidentlyWrong) {
  for (const auto& m : kValidation) FLOORNAV_REQUIRE_DATA(m);
  const Tally t = RunMaps(kValidation, 4);
  ASSERT_EQ(t.trials, 36);
  std::printf("validation subset: right %d, wrong %d of %d\n", t.right, t.wrong, t.trials);
  EXPECT_GE(t.right, kRightValidation) << "right " << t.right << " of " << t.trials;
  EXPECT_EQ(t.wrong, 0);
}

}  // namespace
}  // namespace floornav::localization
