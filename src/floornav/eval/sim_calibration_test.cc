// The calibration procedure in the simulator against the simulator's exact camera, on several
// camera mounts. The camera has its default noise and blur. Odometry is exact for the issue's
// tightest claims (alpha 0.2 deg, 5 mm); with the simulator's default odometry error the
// procedure is checked against what a user needs (1 deg, 1 cm) over several seeds.
#include "floornav/eval/sim_calibration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>

#include "floornav/sim/camera_model.h"

namespace floornav::eval {
namespace {

struct MountCase {
  double height_m;
  double pitch_deg;
};

void ExpectAccurate(const MountCase& m) {
  sim::SimulatorOptions options;
  options.odometry = {};
  options.camera.mount.height_m = m.height_m;
  options.camera.mount.pitch_rad = DegToRad(m.pitch_deg);
  auto result = CalibrateInSimulator(sim::MakeOfficeWorld(), options, camera::CameraOptions{},
                                     SimCalibrationOptions{});
  ASSERT_TRUE(result.has_value()) << result.error().message;
  const TruthCheck& t = result->truth;
  std::printf(
      "mount h=%.2f m pitch=%.0f deg: %zu views, floor points to 3 m: median %.2f mm, max %.2f "
      "mm (%d points); alpha %+.3f deg, dx %+.2f mm, dy %+.2f mm; phase1 rms %.3f px, spread "
      "%.2f mm\n",
      m.height_m, m.pitch_deg, result->images.size(), 1000 * t.median_error_m, 1000 * t.max_error_m,
      t.points, t.alpha_error_deg, t.dx_error_mm, t.dy_error_mm, result->phase1.reprojection_rms_px,
      result->phase2.spread_rms_mm);
  EXPECT_GT(t.points, 100);
  EXPECT_LT(t.median_error_m, 0.01);
  EXPECT_LT(t.max_error_m, 0.03);
  EXPECT_LT(std::abs(t.alpha_error_deg), 0.2);
  EXPECT_LT(std::abs(t.dx_error_mm), 5.0);
  EXPECT_LT(std::abs(t.dy_error_mm), 5.0);
}

TEST(SimCalibrationTest, DefaultMountIsAccurate) { ExpectAccurate({0.6, 28}); }

TEST(SimCalibrationTest, HigherMountIsAccurate) {
  if (std::getenv("FLOORNAV_SANITIZED")) GTEST_SKIP() << "one mount is enough under sanitizers";
  ExpectAccurate({0.8, 32});
}

TEST(SimCalibrationTest, HighSteepMountIsAccurate) {
  if (std::getenv("FLOORNAV_SANITIZED")) GTEST_SKIP() << "one mount is enough under sanitizers";
  ExpectAccurate({1.0, 40});
}

// The simulator's default odometry error (wheel scale and wheel base errors, distance and
// heading noise): phase 2 takes the headings from the camera, so the calibration keeps to the
// accuracy a user needs (alpha within 1 degree, dx and dy within 1 cm, floor points within
// about 1 cm) on every seed.
void ExpectTolerant(std::uint64_t seed) {
  sim::SimulatorOptions options;  // TypicalOdometryError()
  options.seed = seed;
  auto result = CalibrateInSimulator(sim::MakeOfficeWorld(), options, camera::CameraOptions{},
                                     SimCalibrationOptions{});
  ASSERT_TRUE(result.has_value()) << result.error().message;
  const TruthCheck& t = result->truth;
  double worst_correction = 0;
  for (double c : result->phase2.heading_correction_deg) {
    worst_correction = std::max(worst_correction, std::abs(c));
  }
  std::printf(
      "odometry error, seed %llu: %zu views, floor points to 3 m: median %.2f mm, max %.2f mm; "
      "alpha %+.3f deg, dx %+.2f mm, dy %+.2f mm; spread %.2f mm; odometry heading off by up "
      "to %.2f deg; %zu views dropped\n",
      static_cast<unsigned long long>(seed), result->images.size(), 1000 * t.median_error_m,
      1000 * t.max_error_m, t.alpha_error_deg, t.dx_error_mm, t.dy_error_mm,
      result->phase2.spread_rms_mm, worst_correction, result->phase2.dropped_views.size());
  EXPECT_LT(result->phase1.reprojection_rms_px, 0.2);  // phase 1 does not use odometry
  EXPECT_LT(std::abs(t.alpha_error_deg), 1.0);
  EXPECT_LT(std::abs(t.dx_error_mm), 10.0);
  EXPECT_LT(std::abs(t.dy_error_mm), 10.0);
  EXPECT_LT(t.median_error_m, 0.01);
  EXPECT_LT(t.max_error_m, 0.05);
}

TEST(SimCalibrationTest, TypicalOdometryErrorSeed1IsTolerated) { ExpectTolerant(1); }

TEST(SimCalibrationTest, TypicalOdometryErrorOtherSeedsAreTolerated) {
  if (std::getenv("FLOORNAV_SANITIZED")) GTEST_SKIP() << "one seed is enough under sanitizers";
  for (std::uint64_t seed : {2, 3, 4, 5}) ExpectTolerant(seed);
}

}  // namespace
}  // namespace floornav::eval
