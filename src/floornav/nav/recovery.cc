#include "floornav/nav/recovery.h"

#include "floornav/nav/internal/options_check.h"

namespace floornav::nav {

using detail::NonNegative;
using detail::Positive;

Expected<void> Validate(const RecoveryOptions& o) {
  FLOORNAV_NAV_TRY(Positive(o.stuck_window_s, "stuck_window_s"));
  FLOORNAV_NAV_TRY(Positive(o.stuck_progress_m, "stuck_progress_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.back_off_m, "back_off_m"));
  FLOORNAV_NAV_TRY(Positive(o.back_off_mps, "back_off_mps"));
  FLOORNAV_NAV_TRY(NonNegative(o.look_around_rad, "look_around_rad"));
  FLOORNAV_NAV_TRY(Positive(o.look_around_radps, "look_around_radps"));
  FLOORNAV_NAV_TRY(Positive(o.step_timeout_s, "step_timeout_s"));
  if (o.max_consecutive < 1) return MakeError(ErrorCode::kConfig, "max_consecutive must be >= 1");
  return {};
}

bool Recovery::Start(RecoveryStep step, Timestamp now, const Pose2& T_odom_base) {
  ++consecutive_;
  if (consecutive_ > options_.max_consecutive) return false;
  step_ = step;
  step_start_ = now;
  start_odom_ = T_odom_base;
  turned_ = 0.0;
  back_off_only_ = false;
  return true;
}

RecoveryOutput Recovery::Step(Timestamp now, const Pose2& T_odom_base, bool rear_blocked,
                              const std::function<bool()>& back_blocked) {
  if (step_ == RecoveryStep::kBackOff)
    return BackOffStep(now, T_odom_base, rear_blocked, back_blocked);
  const double elapsed = ToSeconds(now - step_start_);
  if (turned_ >= options_.look_around_rad || elapsed > options_.step_timeout_s)
    return {{}, true, nullptr};
  return {{0.0, options_.look_around_radps}, false, "recovering: looking around"};
}

// Backs off until back_off_m is driven, the step times out or the rear (sonar or sweep guard)
// forbids it; then the look-around follows (or, back-off only, the recovery ends).
RecoveryOutput Recovery::BackOffStep(Timestamp now, const Pose2& T_odom_base, bool rear_blocked,
                                     const std::function<bool()>& back_blocked) {
  const RecoveryOptions& o = options_;
  const double elapsed = ToSeconds(now - step_start_);
  const double moved = Distance(T_odom_base.translation(), start_odom_.translation());
  if (moved >= o.back_off_m || elapsed > o.step_timeout_s || rear_blocked || o.back_off_m <= 0 ||
      back_blocked()) {
    if (back_off_only_) return {{}, true, nullptr};
    step_ = RecoveryStep::kLookAround;
    step_start_ = now;
    turned_ = 0.0;
    return {};
  }
  return {BackOffCommand(), false, "recovering: backing off"};
}

}  // namespace floornav::nav
