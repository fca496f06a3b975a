#include "floornav/nav/recovery.h"

#include <gtest/gtest.h>

namespace floornav::nav {
namespace {

Timestamp At(double s) { return Timestamp{FromSeconds(s)}; }
const auto kFree = [] { return false; };

TEST(RecoveryTest, BacksOffThenLooksAroundThenFinishes) {
  RecoveryOptions o;
  Recovery r(o);
  ASSERT_TRUE(r.Start(RecoveryStep::kBackOff, At(0), Pose2{}));
  RecoveryOutput out = r.Step(At(0.1), Pose2{}, false, kFree);
  EXPECT_FALSE(out.finished);
  EXPECT_DOUBLE_EQ(out.command.linear_mps, -o.back_off_mps);
  EXPECT_STREQ(out.status, "recovering: backing off");
  // Backed off far enough: the look-around follows.
  out = r.Step(At(2.0), Pose2{-o.back_off_m, 0.0, 0.0}, false, kFree);
  EXPECT_FALSE(out.finished);
  EXPECT_EQ(r.step(), RecoveryStep::kLookAround);
  out = r.Step(At(2.1), Pose2{-o.back_off_m, 0.0, 0.0}, false, kFree);
  EXPECT_DOUBLE_EQ(out.command.angular_radps, o.look_around_radps);
  r.AddTurn(o.look_around_rad);
  EXPECT_TRUE(r.Step(At(3.0), Pose2{}, false, kFree).finished);
}

TEST(RecoveryTest, ABackOffOnlyRecoveryEndsWhenTheRearOrTheGuardForbidsBackingOff) {
  Recovery r{RecoveryOptions{}};
  ASSERT_TRUE(r.Start(RecoveryStep::kBackOff, At(0), Pose2{}));
  r.SetBackOffOnly();
  EXPECT_TRUE(r.Step(At(0.1), Pose2{}, /*rear_blocked=*/true, kFree).finished);
  ASSERT_TRUE(r.Start(RecoveryStep::kBackOff, At(1), Pose2{}));
  r.SetBackOffOnly();
  bool asked = false;
  EXPECT_TRUE(r.Step(At(1.1), Pose2{}, false, [&] { return asked = true; }).finished);
  EXPECT_TRUE(asked);
}

TEST(RecoveryTest, EachStepEndsAfterItsTimeout) {
  RecoveryOptions o;
  Recovery r(o);
  ASSERT_TRUE(r.Start(RecoveryStep::kLookAround, At(0), Pose2{}));
  EXPECT_FALSE(r.Step(At(o.step_timeout_s), Pose2{}, false, kFree).finished);
  EXPECT_TRUE(r.Step(At(o.step_timeout_s + 0.1), Pose2{}, false, kFree).finished);
}

TEST(RecoveryTest, MoreThanMaxConsecutiveRecoveriesAreRefusedUntilProgress) {
  RecoveryOptions o;
  o.max_consecutive = 2;
  Recovery r(o);
  EXPECT_TRUE(r.Start(RecoveryStep::kBackOff, At(0), Pose2{}));
  EXPECT_TRUE(r.Start(RecoveryStep::kBackOff, At(1), Pose2{}));
  EXPECT_FALSE(r.Start(RecoveryStep::kBackOff, At(2), Pose2{}));
  r.ResetCount();
  EXPECT_EQ(r.consecutive(), 0);
  EXPECT_TRUE(r.Start(RecoveryStep::kBackOff, At(3), Pose2{}));
}

TEST(RecoveryTest, OptionsValidate) {
  EXPECT_TRUE(Validate(RecoveryOptions{}).has_value());
  RecoveryOptions bad;
  bad.max_consecutive = 0;
  EXPECT_FALSE(Validate(bad).has_value());
}

}  // namespace
}  // namespace floornav::nav
