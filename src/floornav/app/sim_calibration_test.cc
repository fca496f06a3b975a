// The calibration procedure in the simulator against the simulator's exact camera, on several
// camera mounts. The camera has its default noise and blur. Odometry is exact for the accuracy
// claims: with the typical odometry error (about 1 degree per turn) phase 2 cannot reach 0.2
// degrees, and the last test checks that the procedure then says how uncertain it is.
#include "floornav/app/sim_calibration.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include "floornav/sim/camera_model.h"

namespace floornav::app {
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

TEST(SimCalibrationTest, TypicalOdometryErrorShowsInTheReportedUncertainty) {
  sim::SimulatorOptions options;  // TypicalOdometryError()
  auto result = CalibrateInSimulator(sim::MakeOfficeWorld(), options, camera::CameraOptions{},
                                     SimCalibrationOptions{});
  ASSERT_TRUE(result.has_value()) << result.error().message;
  std::printf(
      "typical odometry error: alpha %+.3f deg (sigma %.3f), dx %+.1f mm (sigma %.1f), "
      "dy %+.1f mm (sigma %.1f), spread %.2f mm\n",
      result->truth.alpha_error_deg, result->phase2.alpha_sigma_deg, result->truth.dx_error_mm,
      result->phase2.dx_sigma_mm, result->truth.dy_error_mm, result->phase2.dy_sigma_mm,
      result->phase2.spread_rms_mm);
  // Phase 1 does not use odometry: still sub-pixel.
  EXPECT_LT(result->phase1.reprojection_rms_px, 0.2);
  // The spread reveals the odometry error, and the uncertainties are not understated.
  EXPECT_GT(result->phase2.spread_rms_mm, 1.0);
  EXPECT_GT(result->phase2.alpha_sigma_deg, 0.05);
}

}  // namespace
}  // namespace floornav::app
