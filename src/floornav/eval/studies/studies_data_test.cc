// The studies on validation data, with bounds a few points around what they measure (not
// around a baseline), so that a regression of a few points fails. Validation data is never
// used to choose a parameter; these tests only watch it.
#include <gtest/gtest.h>

#include <algorithm>

#include "floornav/core/testing/test_support.h"
#include "floornav/eval/splits.h"
#include "floornav/eval/studies/planning_study.h"
#include "floornav/eval/studies/sim_calibration_study.h"
#include "floornav/eval/studies/sim_vision_study.h"
#include "floornav/eval/studies/vision_study.h"

namespace floornav::eval::studies {
namespace {

// Measured on the validation photos with the default options (docs/results.md has the table).
constexpr double kValidationIoU = 0.6415;
// dao/arena2's every query. Exact mode matches the optimum up to the rounding of the
// reference lengths (8 decimals), so any excess beyond that is a regression.
constexpr int kArena2Queries = 929;
constexpr double kArena2ExcessBound = 1e-6;
// The simulated calibration in the validation building jsk_eng6_3f on validation seeds: every
// one succeeds within the mission's limits (docs/results.md has its median floor error).
constexpr double kJskMedianFloorErrorM = 0.0065;
// The navigator's simulated frames in the validation buildings on the validation seed, the
// first kSimFrames of each (the full study's 100 are in docs/results.md): mean floor IoU.
constexpr int kSimFrames = 30;
constexpr double kSimDefaultIoU = 0.935;
constexpr double kSimLearnedIoU = 0.939;

const Measurement& Find(const std::vector<Measurement>& ms, const std::string& metric,
                        const std::string& conditions) {
  auto it = std::find_if(ms.begin(), ms.end(), [&](const Measurement& m) {
    return m.metric == metric && m.conditions == conditions;
  });
  EXPECT_NE(it, ms.end()) << metric << " / " << conditions;
  return *it;
}

TEST(StudiesDataTest, VisionDefaultProfileOnValidationPhotos) {
  FLOORNAV_REQUIRE_DATA("vision/hospital-floor/images");
  auto splits = LoadSplits(DefaultSplitsPath());
  ASSERT_TRUE(splits) << splits.error().ToString();
  VisionStudyInputs in;
  in.data_dir = floornav::testing::SharedDataDir().string();
  in.photos = splits->hospital_floor.validation;
  in.profiles = {"default"};
  auto ms = RunVisionStudy(in);
  ASSERT_TRUE(ms) << ms.error().ToString();
  const auto& iou = Find(*ms, "floor IoU", "profile default, all pixels");
  EXPECT_EQ(iou.items, static_cast<int>(in.photos.size()));
  EXPECT_NEAR(iou.value, kValidationIoU, 0.03);
}

TEST(StudiesDataTest, PlanningExactnessOnAValidationMap) {
  FLOORNAV_REQUIRE_DATA("planning/anyangle/dao/arena2.map.scen");
  PlanningStudyInputs in;
  in.data_dir = floornav::testing::SharedDataDir().string();
  in.maps = {"dao/arena2"};
  auto ms = RunPlanningStudy(in);
  ASSERT_TRUE(ms) << ms.error().ToString();
  const auto& solved = Find(*ms, "queries solved", "dao/arena2");
  EXPECT_EQ(solved.value, 1.0);
  EXPECT_EQ(solved.items, kArena2Queries);
  EXPECT_NEAR(Find(*ms, "mean relative excess", "dao/arena2").value, 0.0, kArena2ExcessBound);
  EXPECT_LE(Find(*ms, "max relative excess", "dao/arena2").value, kArena2ExcessBound);
}

TEST(StudiesDataTest, SimulatedCalibrationInAValidationBuilding) {
  FLOORNAV_REQUIRE_DATA("maps/jsk_eng6_3f");
  SimCalibrationStudyInputs in;
  in.data_dir = floornav::testing::SharedDataDir().string();
  in.worlds = {"jsk_eng6_3f"};
  in.first_seed = 1000;
  in.seeds = 3;
  auto ms = RunSimCalibrationStudy(in, RunConfig{});
  ASSERT_TRUE(ms) << ms.error().ToString();
  const std::string c = "jsk_eng6_3f, seeds 1000-1002, the 0.21 m square, against the exact camera";
  EXPECT_EQ(Find(*ms, "simulated: within the mission's limits (5 cm, 2 deg)", c).value, 1.0);
  EXPECT_NEAR(Find(*ms, "simulated: median floor error (m)", c).value, kJskMedianFloorErrorM,
              0.0015);
}

TEST(StudiesDataTest, VisionOnSimulatedFramesOfTheValidationBuildings) {
  FLOORNAV_REQUIRE_DATA("maps/strands_g4s");
  auto splits = LoadSplits(DefaultSplitsPath());
  ASSERT_TRUE(splits) << splits.error().ToString();
  SimVisionStudyInputs in;
  in.data_dir = floornav::testing::SharedDataDir().string();
  in.worlds = splits->worlds.validation;
  in.seed = splits->Seeds("validation").first;
  in.frames_per_world = kSimFrames;
  in.profiles = {"default", "learned"};
  auto ms = RunSimVisionStudy(in, RunConfig{});
  ASSERT_TRUE(ms) << ms.error().ToString();
  const std::string c = "simulator frames, the split's worlds, its first seed, profile ";
  const auto& d = Find(*ms, "floor IoU", c + "default, all pixels");
  EXPECT_EQ(d.items, kSimFrames * static_cast<int>(in.worlds.size()));
  EXPECT_NEAR(d.value, kSimDefaultIoU, 0.02);
  EXPECT_NEAR(Find(*ms, "floor IoU", c + "learned, all pixels").value, kSimLearnedIoU, 0.02);
}

}  // namespace
}  // namespace floornav::eval::studies
