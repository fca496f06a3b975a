// The calibration procedure in the simulator, default noise (camera noise and blur, typical
// odometry error), against the simulator's exact camera, on several camera mounts.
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

TEST(SimCalibrationTest, LowShallowMountIsAccurate) {
  if (std::getenv("FLOORNAV_SANITIZED")) GTEST_SKIP() << "one mount is enough under sanitizers";
  ExpectAccurate({0.45, 22});
}

TEST(SimCalibrationTest, HighSteepMountIsAccurate) {
  if (std::getenv("FLOORNAV_SANITIZED")) GTEST_SKIP() << "one mount is enough under sanitizers";
  ExpectAccurate({1.0, 40});
}

}  // namespace
}  // namespace floornav::app
