#include "floornav/core/geometry.h"

#include <gtest/gtest.h>

#include <random>

namespace floornav {
namespace {

constexpr double kTol = 1e-12;

void ExpectPoseNear(const Pose2& a, const Pose2& b, double tol = 1e-9) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(AngleDifference(a.yaw_rad, b.yaw_rad), 0.0, tol);
}

TEST(NormalizeAngleTest, WrapsIntoHalfOpenRangeAroundZero) {
  EXPECT_NEAR(NormalizeAngle(0.0), 0.0, kTol);
  EXPECT_NEAR(NormalizeAngle(kPi), -kPi, kTol);
  EXPECT_NEAR(NormalizeAngle(-kPi), -kPi, kTol);
  EXPECT_NEAR(NormalizeAngle(3 * kPi / 2), -kPi / 2, kTol);
  EXPECT_NEAR(NormalizeAngle(-3 * kPi / 2), kPi / 2, kTol);
  EXPECT_NEAR(NormalizeAngle(100 * kPi + 0.25), 0.25, 1e-9);
  for (double a = -20; a < 20; a += 0.37) {
    const double n = NormalizeAngle(a);
    EXPECT_GE(n, -kPi);
    EXPECT_LT(n, kPi);
    EXPECT_NEAR(std::sin(n), std::sin(a), 1e-9);
    EXPECT_NEAR(std::cos(n), std::cos(a), 1e-9);
  }
}

TEST(AngleDifferenceTest, TakesTheShortWayAcrossPlusMinusPi) {
  EXPECT_NEAR(AngleDifference(kPi - 0.1, -kPi + 0.1), -0.2, 1e-12);
  EXPECT_NEAR(AngleDifference(-kPi + 0.1, kPi - 0.1), 0.2, 1e-12);
}

TEST(Pose2Test, ComposeWithInverseIsIdentity) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-10, 10);
  for (int i = 0; i < 200; ++i) {
    const Pose2 T{u(rng), u(rng), u(rng)};
    ExpectPoseNear(T * Inverse(T), Pose2{});
    ExpectPoseNear(Inverse(T) * T, Pose2{});
    ExpectPoseNear(Inverse(Inverse(T)), T);
  }
}

TEST(Pose2Test, ComposeIsAssociativeAndMatchesPointApplication) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-5, 5);
  for (int i = 0; i < 100; ++i) {
    const Pose2 a{u(rng), u(rng), u(rng)}, b{u(rng), u(rng), u(rng)}, c{u(rng), u(rng), u(rng)};
    ExpectPoseNear((a * b) * c, a * (b * c));
    const Point2 p{u(rng), u(rng)};
    const Point2 q1 = (a * b) * p;
    const Point2 q2 = a * (b * p);
    EXPECT_NEAR(q1.x, q2.x, 1e-9);
    EXPECT_NEAR(q1.y, q2.y, 1e-9);
  }
}

TEST(Pose2Test, ApplyRotatesThenTranslates) {
  const Pose2 T_map_base{1.0, 2.0, kPi / 2};
  const Point2 p_map = T_map_base * Point2{1.0, 0.0};  // one metre ahead of the robot
  EXPECT_NEAR(p_map.x, 1.0, kTol);
  EXPECT_NEAR(p_map.y, 3.0, kTol);
}

TEST(Pose2Test, InterpolateTakesShortestArcAndHitsEndpoints) {
  const Pose2 a{0, 0, kPi - 0.1}, b{2, 4, -kPi + 0.1};
  ExpectPoseNear(Interpolate(a, b, 0.0), a);
  ExpectPoseNear(Interpolate(a, b, 1.0), b);
  const Pose2 mid = Interpolate(a, b, 0.5);
  EXPECT_NEAR(mid.x, 1.0, kTol);
  EXPECT_NEAR(mid.y, 2.0, kTol);
  EXPECT_NEAR(std::abs(mid.yaw_rad), kPi, 1e-9);  // through pi, not through zero
}

}  // namespace
}  // namespace floornav
