// Simulator: a robot placed at an unknown pose in the built-in office drives a few metres,
// builds a local map from range scans of the ground-truth world, and localizes in the office
// map. (Scans are ray-cast on the world's ground-truth raster: the sim's own sensors are
// exercised by the sim's tests.)
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <random>

#include "floornav/localization/map_matcher.h"
#include "floornav/localization/testing/localization_testing.h"
#include "floornav/sim/world.h"

namespace floornav::localization {
namespace {

using mapping::CellState;

double CastRay(const mapping::OccupancyGrid& grid, Point2 from, double angle, double max_m) {
  const double step = 0.5 * grid.resolution_m();
  const Point2 d{std::cos(angle), std::sin(angle)};
  for (double r = 0; r < max_m; r += step) {
    if (grid.StateAt(from + r * d) == CellState::kOccupied) return r;
  }
  return max_m;
}

bool PathClear(const mapping::OccupancyGrid& grid, const Pose2& start, double length_m) {
  const Point2 d{std::cos(start.yaw_rad), std::sin(start.yaw_rad)};
  for (double s = 0; s <= length_m; s += 0.05) {
    const Point2 p = start.translation() + s * d;
    for (double dx : {-0.3, 0.0, 0.3})
      for (double dy : {-0.3, 0.0, 0.3})
        if (grid.StateAt(p + Point2{dx, dy}) != CellState::kFree) return false;
  }
  return true;
}

TEST(LocalizationSimTest, RobotAtAnUnknownPoseInTheOfficeLocalizesAfterAFewMetres) {
  const sim::World world = sim::MakeOfficeWorld();
  const mapping::OccupancyGrid global = sim::RasterizeWorld(world, 0.05);
  const MapMatcher matcher(global, PaperProfile());
  const auto& g = global.geometry();
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> ux(g.origin.x, g.origin.x + g.width_m());
  std::uniform_real_distribution<double> uy(g.origin.y, g.origin.y + g.height_m());
  std::uniform_real_distribution<double> uyaw(-kPi, kPi);
  std::normal_distribution<double> noise(0.0, 0.01);
  const int wanted = std::getenv("FLOORNAV_SANITIZED") ? 5 : 20;
  const double drive_m = 3.0;
  const double max_range_m = 6.0;
  int trials = 0, success = 0, wrong_confident = 0;
  for (int attempt = 0; trials < wanted && attempt < 5000; ++attempt) {
    const Pose2 start{ux(rng), uy(rng), uyaw(rng)};
    if (!PathClear(global, start, drive_m)) continue;
    // Scans every 0.5 m along the drive, then a quarter turn in place at the end.
    std::vector<testing::LaserScan> scans;
    std::vector<Pose2> poses;
    for (double s = 0; s <= drive_m + 1e-9; s += 0.5) {
      poses.push_back({start.x + s * std::cos(start.yaw_rad), start.y + s * std::sin(start.yaw_rad),
                       start.yaw_rad});
    }
    for (double turn : {0.4, 0.8, 1.2, 1.6}) {
      Pose2 p = poses.back();
      p.yaw_rad = NormalizeAngle(start.yaw_rad + turn);
      poses.push_back(p);
    }
    for (const Pose2& pose : poses) {
      testing::LaserScan scan;
      scan.laser_pose = pose;
      for (int k = 0; k < 180; ++k) {
        const double a = -kPi / 2 + k * kPi / 180;
        const double r = CastRay(global, pose.translation(), pose.yaw_rad + a, max_range_m);
        scan.ranges_m.push_back(r >= max_range_m ? 80.0 : r + noise(rng));
      }
      scans.push_back(std::move(scan));
    }
    // Drawn in the robot's start frame: the robot does not know where it is.
    const auto local =
        testing::BuildLocalMap(scans, 0, scans.size(), start, 0.05, max_range_m - 0.01);
    ++trials;
    const auto r = matcher.Match(local);
    ASSERT_TRUE(r) << r.error().ToString();
    const double err_m = Distance(r->T_global_local.translation(), start.translation());
    const double err_deg =
        RadToDeg(std::abs(AngleDifference(r->T_global_local.yaw_rad, start.yaw_rad)));
    const bool correct = err_m <= 0.15 && err_deg <= 3.0;
    if (r->status == LocalizationResult::kLocalized) {
      if (correct) {
        ++success;
      } else {
        ++wrong_confident;
        std::printf("  wrong: start (%.2f %.2f %.1f) err %.2f m %.1f deg\n", start.x, start.y,
                    RadToDeg(start.yaw_rad), err_m, err_deg);
      }
    }
  }
  std::printf(
      "office, %.0f m drive: %d trials: success %.0f%%, wrong-and-confident %.0f%%, "
      "ambiguous/not-localized %.0f%%\n",
      drive_m, trials, 100.0 * success / trials, 100.0 * wrong_confident / trials,
      100.0 * (trials - success - wrong_confident) / trials);
  ASSERT_EQ(trials, wanted);
  EXPECT_GE(success, 0.6 * trials);  // 65% at the time of writing; the rest is not confident
  EXPECT_LE(wrong_confident, 0.05 * trials);
}

}  // namespace
}  // namespace floornav::localization
