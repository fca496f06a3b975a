#include "floornav/nav/wall_heading.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace floornav::nav {
namespace {

constexpr double kPi = std::numbers::pi;

WallHeadingOptions On() {
  WallHeadingOptions o;
  o.enabled = true;  // off by default
  return o;
}

// Foot points along a wall from a to b in base_link, spaced like every third image column at
// 2 m (about 2.5 cm), with range noise.
void AddWall(std::vector<Point2>& points, Point2 a, Point2 b, std::mt19937& rng,
             double noise_m = 0.005) {
  std::normal_distribution<double> noise(0.0, noise_m);
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  const int n = static_cast<int>(len / 0.025);
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    points.push_back({a.x + t * (b.x - a.x) + noise(rng), a.y + t * (b.y - a.y) + noise(rng)});
  }
}

// A corridor corner seen from base_link: a wall ahead and one on the left, at right angles,
// both rotated by `rotation` (the building's axis seen from a robot turned by -rotation).
std::vector<Point2> CornerView(double rotation, std::mt19937& rng) {
  auto rot = [&](Point2 p) {
    const double c = std::cos(rotation), s = std::sin(rotation);
    return Point2{c * p.x - s * p.y, s * p.x + c * p.y};
  };
  std::vector<Point2> points;
  AddWall(points, rot({2.0, -1.0}), rot({2.0, 1.0}), rng);  // ahead, across the view
  AddWall(points, rot({2.0, 1.0}), rot({0.6, 1.0}), rng);   // the left wall, along it
  return points;
}

TEST(WallRunsTest, FindsBothWallsOfACornerWithTheirDirections) {
  std::mt19937 rng(3);
  const std::vector<WallRun> runs = FindWallRuns(CornerView(0.3, rng), WallHeadingOptions{});
  ASSERT_EQ(runs.size(), 2u);
  // Directions modulo pi: the wall ahead at 0.3 + pi/2, the side wall at 0.3.
  EXPECT_NEAR(std::remainder(runs[0].angle_rad - (0.3 + kPi / 2), kPi), 0.0, 0.01);
  EXPECT_NEAR(std::remainder(runs[1].angle_rad - 0.3, kPi), 0.0, 0.01);
  EXPECT_NEAR(runs[0].length_m, 2.0, 0.05);
  EXPECT_NEAR(runs[1].length_m, 1.4, 0.05);
}

TEST(WallRunsTest, APersonsRoundBodyAndScatteredLegsAreNoWalls) {
  std::mt19937 rng(4);
  std::vector<Point2> points;
  for (int i = 0; i <= 20; ++i) {  // the near half of a 0.25 m radius body, 1.5 m ahead
    const double a = kPi / 2 + kPi * i / 20;
    points.push_back({1.5 + 0.25 * std::cos(a), 0.25 * std::sin(a)});
  }
  for (int i = 0; i < 6; ++i) points.push_back({2.0 + 0.4 * i, -1.0 + 0.35 * i});  // legs
  EXPECT_TRUE(FindWallRuns(points, WallHeadingOptions{}).empty());
}

TEST(WallHeadingTest, LocksTheAxisThenMeasuresAHeadingErrorAgainstIt) {
  std::mt19937 rng(5);
  WallHeading heading{On()};
  // Start: the estimate is right (yaw 0.2, truth 0.2); the building's axis is at 0.1 in the
  // map, so seen from the robot the walls are rotated by 0.1 - 0.2.
  const Pose2 start{1.0, 2.0, 0.2};
  int frames = 0;
  while (!heading.axis_rad() && frames < 10) {
    heading.Observe(CornerView(0.1 - 0.2, rng), start);
    ++frames;
  }
  ASSERT_TRUE(heading.axis_rad().has_value());
  EXPECT_LE(frames, 3);  // 3.4 m of wall per frame, 6 m to lock
  EXPECT_NEAR(*heading.axis_rad(), 0.1, 0.01);
  // Later the robot truly heads 1.0 but believes 1.05: the estimate is 0.05 too high.
  const WallHeadingResult r = heading.Observe(CornerView(0.1 - 1.0, rng), {3.0, 4.0, 1.05});
  EXPECT_TRUE(r.locked);
  EXPECT_EQ(r.used, 2);
  EXPECT_NEAR(r.error_rad, 0.05, 0.01);
  EXPECT_LT(r.correction_rad, 0.0);  // turn the estimate back, by at most max_step_rad
  EXPECT_GE(r.correction_rad, -WallHeadingOptions{}.max_step_rad - 1e-12);
}

TEST(WallHeadingTest, RepeatedCorrectionsRemoveADrift) {
  std::mt19937 rng(6);
  WallHeading heading{On()};
  for (int i = 0; i < 3; ++i) heading.Observe(CornerView(0.0, rng), {0, 0, 0});
  ASSERT_TRUE(heading.axis_rad().has_value());
  double believed = 0.6 + 0.08, truth = 0.6;  // 0.08 rad of drift
  for (int i = 0; i < 200; ++i) {
    const WallHeadingResult r = heading.Observe(CornerView(-truth, rng), {0, 0, believed});
    believed += r.correction_rad;
  }
  EXPECT_NEAR(believed, truth, 0.005);
}

TEST(WallHeadingTest, WallsOffTheAxisAreIgnored) {
  std::mt19937 rng(7);
  WallHeading heading{On()};
  for (int i = 0; i < 3; ++i) heading.Observe(CornerView(0.0, rng), {0, 0, 0});
  ASSERT_TRUE(heading.axis_rad().has_value());
  // A wall at 30 degrees to the building's axis says nothing about the heading.
  const WallHeadingResult r = heading.Observe(CornerView(kPi / 6, rng), {0, 0, 0});
  EXPECT_EQ(r.runs, 2);
  EXPECT_EQ(r.used, 0);
  EXPECT_EQ(r.correction_rad, 0.0);
}

TEST(WallHeadingTest, FirstWallsThatDisagreeNeverLock) {
  std::mt19937 rng(8);
  WallHeading heading{On()};
  // Walls at 0 and at 0.4 rad alternate: no common axis within 0.04 rad.
  for (int i = 0; i < 20; ++i) heading.Observe(CornerView(i % 2 == 0 ? 0.0 : 0.4, rng), {0, 0, 0});
  EXPECT_FALSE(heading.axis_rad().has_value());
  const WallHeadingResult r = heading.Observe(CornerView(0.02, rng), {0, 0, 0});
  EXPECT_FALSE(r.locked);
  EXPECT_EQ(r.correction_rad, 0.0);
}

// Clutter among the first walls (a real building map: desks, chairs, scan artefacts): one
// view in four sees walls at a random angle. Measured at Willow Garage: 63% of the first 10 m
// of runs lay within 0.04 rad of the building's axis, 71% of the first 12 m, and the spread
// test alone never locked there.
TEST(WallHeadingTest, ClutterAmongTheFirstWallsLocksOnTheMajorityAxis) {
  auto learn = [](bool on_inliers) {
    std::mt19937 rng(10);
    std::uniform_real_distribution<double> any(-kPi / 4, kPi / 4);
    WallHeadingOptions o = On();
    o.lock_on_inliers = on_inliers;
    WallHeading heading{o};
    for (int i = 0; i < 9; ++i) heading.Observe(CornerView(i % 4 == 0 ? any(rng) : 0.3, rng), {});
    return heading.axis_rad();
  };
  const std::optional<double> axis = learn(true);
  ASSERT_TRUE(axis.has_value());
  EXPECT_NEAR(*axis, 0.3, 0.01);
  EXPECT_FALSE(learn(false).has_value());
}

TEST(WallHeadingTest, DisabledCorrectsNothing) {
  std::mt19937 rng(9);
  WallHeadingOptions off;
  off.enabled = false;
  WallHeading heading{off};
  for (int i = 0; i < 5; ++i) heading.Observe(CornerView(0.0, rng), {0, 0, 0});
  EXPECT_FALSE(heading.axis_rad().has_value());
  EXPECT_EQ(heading.Observe(CornerView(-0.05, rng), {0, 0, 0}).correction_rad, 0.0);
}

TEST(WallHeadingTest, RejectsBadOptions) {
  WallHeadingOptions o;
  o.gain = 0.0;
  EXPECT_FALSE(Validate(o).has_value());
  o = {};
  o.lock_min_inlier_fraction = 0.5;  // two axes could tie
  EXPECT_FALSE(Validate(o).has_value());
  o = {};
  o.max_deviation_rad = 1.0;
  EXPECT_FALSE(Validate(o).has_value());
  o = {};
  o.lock_window_m = 1.0;
  EXPECT_FALSE(Validate(o).has_value());
  EXPECT_TRUE(Validate(WallHeadingOptions{}).has_value());
}

}  // namespace
}  // namespace floornav::nav
