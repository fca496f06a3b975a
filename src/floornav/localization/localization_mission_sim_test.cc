// The mission's kidnapped robot (app/mission.cc phase 3, nav LocalizeStep) in the simulator:
// the reference map is built along a tour of the office by the mission's own pipeline
// (rendered frames, default vision profile, exact floor camera, frame integrator within 3 m,
// 0.05 m vote grid); at random clear poses inside the mapped area the robot turns once in place
// and builds a local map the same way, in a frame of its own; the matcher must find where that
// local map sits, or say it does not know. The longer measurement is localization_sim_study.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "floornav/localization/map_matcher.h"
#include "floornav/localization/testing/sim_relocalization.h"

namespace floornav::localization {
namespace {

bool Sanitized() { return std::getenv("FLOORNAV_SANITIZED") != nullptr; }

struct Outcome {
  int trials = 0, success = 0, wrong = 0;
};

// Matches every trial's local map; "wrong" = localized more than 0.4 m or 6 degrees off.
Outcome MatchAll(const MapMatcher& matcher, const std::vector<testing::KidnapTrial>& trials,
                 const char* name) {
  Outcome out;
  for (const auto& trial : trials) {
    const auto r = matcher.Match(trial.local);
    EXPECT_TRUE(r) << r.error().ToString();
    if (!r) continue;
    ++out.trials;
    if (r->status != LocalizationResult::kLocalized) continue;
    const double err_m =
        Distance(r->T_global_local.translation(), trial.T_global_local.translation());
    const double err_deg = RadToDeg(
        std::abs(AngleDifference(r->T_global_local.yaw_rad, trial.T_global_local.yaw_rad)));
    if (err_m <= 0.15 && err_deg <= 3.0) {
      ++out.success;
    } else if (err_m > 0.4 || err_deg > 6.0) {
      ++out.wrong;
      std::printf("  %s wrong: at (%.2f %.2f %.0f deg), error %.2f m %.1f deg\n", name,
                  trial.true_start.x, trial.true_start.y, RadToDeg(trial.true_start.yaw_rad), err_m,
                  err_deg);
    }
  }
  std::printf("office, one turn in place, 3 m, %s: %d trials: success %.0f%%, wrong %.0f%%\n", name,
              out.trials, 100.0 * out.success / std::max(1, out.trials),
              100.0 * out.wrong / std::max(1, out.trials));
  return out;
}

TEST(LocalizationMissionSimTest, KidnappedRobotAfterOneTurnIsRarelyWrong) {
  testing::SimRelocalizationOptions o;
  o.tour = "full";
  o.half_resolution = true;  // same optics, 4x cheaper frames: keeps the test in seconds
  if (Sanitized()) {         // fewer frames (the vote grid still gets two free votes per cell)
    o.tour_step_m = 0.25;
    o.tour_turn_rad = 0.25;
    o.spin_step_rad = 0.2;
  }
  auto harness = testing::SimRelocalization::Make(o);
  ASSERT_TRUE(harness) << harness.error().ToString();
  std::mt19937_64 rng(5);
  std::vector<testing::KidnapTrial> trials;
  for (int i = 0; i < (Sanitized() ? 4 : 16); ++i) {
    const auto pose = (*harness)->RandomKidnapPose(rng);
    ASSERT_TRUE(pose.has_value());
    trials.push_back((*harness)->BuildLocalMap(*pose));
  }
  LocalizerOptions corr = PaperProfile();
  corr.correlative_below_angles = 1000;
  corr.correlative_max_wall_length_m = 1000;
  const Outcome angles =
      MatchAll(MapMatcher((*harness)->reference(), PaperProfile()), trials, "angle votes");
  const Outcome correlative =
      MatchAll(MapMatcher((*harness)->reference(), corr), trials, "correlative");
  // What a single turn within 3 m gives in this office (geometrically ambiguous: most places
  // see one or two walls): the matcher must mostly say so rather than be wrong.
  EXPECT_LE(correlative.wrong, std::max(1, correlative.trials / 10));
  EXPECT_LE(correlative.wrong, angles.wrong + 1);
}

}  // namespace
}  // namespace floornav::localization
