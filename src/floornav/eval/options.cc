#include <cmath>

#include "floornav/eval/acceptance_options.h"
#include "floornav/eval/mission_options.h"

namespace floornav::eval {

namespace {

Expected<void> Positive(double value, const char* name) {
  if (!(value > 0) || !std::isfinite(value))
    return MakeError(ErrorCode::kConfig, "{} must be positive, got {}", name, value);
  return {};
}

Expected<void> NotNegative(double value, const char* name) {
  if (!(value >= 0) || !std::isfinite(value))
    return MakeError(ErrorCode::kConfig, "{} must not be negative, got {}", name, value);
  return {};
}

Expected<void> AtLeastOne(int value, const char* name) {
  if (value < 1) return MakeError(ErrorCode::kConfig, "{} must be at least 1, got {}", name, value);
  return {};
}

}  // namespace

Expected<void> Validate(const MissionOptions& o) {
  for (auto ok :
       {Positive(o.control_period_s, "control_period_s"),
        Positive(o.phase_timeout_s, "phase_timeout_s"), AtLeastOne(o.frame_every, "frame_every"),
        NotNegative(o.look_around_rad, "look_around_rad"), NotNegative(o.survey_s, "survey_s"),
        NotNegative(o.autosave_period_s, "autosave_period_s"),
        Positive(o.max_calibration_error_m, "max_calibration_error_m"),
        Positive(o.max_calibration_alpha_error_deg, "max_calibration_alpha_error_deg")})
    if (!ok) return ok;
  if (o.kidnap_spot != "known" && o.kidnap_spot != "random")
    return MakeError(ErrorCode::kConfig, "kidnap_spot must be known or random, got '{}'",
                     o.kidnap_spot);
  return {};
}

Expected<void> Validate(const AcceptanceOptions& o) {
  for (auto ok :
       {AtLeastOne(o.goals_per_world, "goals_per_world"),
        NotNegative(o.min_goal_distance_m, "min_goal_distance_m"),
        Positive(o.goal_timeout_s, "goal_timeout_s"),
        Positive(o.control_period_s, "control_period_s"), AtLeastOne(o.frame_every, "frame_every")})
    if (!ok) return ok;
  if (o.max_goal_distance_m < o.min_goal_distance_m)
    return MakeError(ErrorCode::kConfig,
                     "max_goal_distance_m ({}) must not be less than min_goal_distance_m ({})",
                     o.max_goal_distance_m, o.min_goal_distance_m);
  if (o.people < -1)
    return MakeError(ErrorCode::kConfig, "people must be -1 (the default) or >= 0, got {}",
                     o.people);
  return {};
}

}  // namespace floornav::eval
