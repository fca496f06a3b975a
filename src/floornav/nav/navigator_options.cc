// The navigator's options: the checks of its own sections and the whole configuration.
#include "floornav/nav/navigator_options.h"

#include <cmath>

#include "floornav/nav/internal/options_check.h"

namespace floornav::nav {

using detail::NonNegative;
using detail::Positive;

Expected<void> Validate(const ReplanOptions& o) {
  FLOORNAV_NAV_TRY(Positive(o.path_check_period_s, "path_check_period_s"));
  FLOORNAV_NAV_TRY(Positive(o.off_path_m, "off_path_m"));
  FLOORNAV_NAV_TRY(Positive(o.improvement_check_period_s, "improvement_check_period_s"));
  if (!(o.improvement_ratio >= 0 && o.improvement_ratio < 1))
    return MakeError(ErrorCode::kConfig, "improvement_ratio must lie in [0, 1)");
  FLOORNAV_NAV_TRY(NonNegative(o.planning_pad_m, "planning_pad_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.sonar_obstacle_lifetime_s, "sonar_obstacle_lifetime_s"));
  FLOORNAV_NAV_TRY(NonNegative(o.transient_obstacle_s, "transient_obstacle_s"));
  FLOORNAV_NAV_TRY(NonNegative(o.failure_retry_s, "failure_retry_s"));
  if (o.max_plan_failures < 1)
    return MakeError(ErrorCode::kConfig, "max_plan_failures must be >= 1");
  FLOORNAV_NAV_TRY(NonNegative(o.goal_shift_m, "goal_shift_m"));
  if (!std::isfinite(o.squeeze_margin_m))
    return MakeError(ErrorCode::kConfig, "squeeze_margin_m must be finite (negative: never)");
  if (!std::isfinite(o.live_squeeze_margin_m))
    return MakeError(ErrorCode::kConfig, "live_squeeze_margin_m must be finite (negative: never)");
  FLOORNAV_NAV_TRY(Positive(o.squeeze_distance_m, "squeeze_distance_m"));
  if (o.forget != "barrier" && o.forget != "all")
    return MakeError(ErrorCode::kConfig, "forget must be barrier or all, got '{}'", o.forget);
  return {};
}

Expected<void> Validate(const NavigatorTuning& o) {
  FLOORNAV_NAV_TRY(Positive(o.robot_width_m, "robot_width_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.safety_margin_m, "safety_margin_m"));
  if (!(o.unknown_cost >= 1.0 && std::isfinite(o.unknown_cost)))
    return MakeError(ErrorCode::kConfig, "unknown_cost must be >= 1 (got {})", o.unknown_cost);
  FLOORNAV_NAV_TRY_SECTION(Validate(o.follower), "follower");
  FLOORNAV_NAV_TRY_SECTION(Validate(o.safety), "safety");
  FLOORNAV_NAV_TRY_SECTION(Validate(o.replanning), "replanning");
  FLOORNAV_NAV_TRY_SECTION(Validate(o.recovery), "recovery");
  FLOORNAV_NAV_TRY_SECTION(Validate(o.relocalization), "relocalization");
  FLOORNAV_NAV_TRY_SECTION(Validate(o.explore), "explore");
  FLOORNAV_NAV_TRY_SECTION(Validate(o.gyro), "gyro");
  FLOORNAV_NAV_TRY(Validate(o.tracking));
  FLOORNAV_NAV_TRY(Validate(o.wall_heading));
  FLOORNAV_NAV_TRY(Validate(o.floor_odometry));
  FLOORNAV_NAV_TRY(NonNegative(o.frame_min_period_s, "frame_min_period_s"));
  FLOORNAV_NAV_TRY(NonNegative(o.sonar_clearing_gap_m, "sonar_clearing_gap_m"));
  FLOORNAV_NAV_TRY(Positive(o.trajectory_spacing_m, "trajectory_spacing_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.goal_timeout_s, "goal_timeout_s"));
  return {};
}

Expected<void> Validate(const NavigatorOptions& o) {
  FLOORNAV_NAV_TRY(Validate(static_cast<const NavigatorTuning&>(o)));
  FLOORNAV_NAV_TRY_SECTION(vision::Validate(o.vision), "vision");
  FLOORNAV_NAV_TRY_SECTION(mapping::Validate(o.mapping.grid), "mapping.grid");
  FLOORNAV_NAV_TRY_SECTION(mapping::Validate(o.mapping.frame), "mapping.frame");
  FLOORNAV_NAV_TRY_SECTION(mapping::Validate(o.mapping.sonar), "mapping.sonar");
  FLOORNAV_NAV_TRY_SECTION(planning::Validate(o.planning), "planning");
  FLOORNAV_NAV_TRY_SECTION(localization::Validate(o.localization), "localization");
  return {};
}

NavigatorOptions MakeNavigatorOptions(const NavigatorTuning& nav,
                                      const vision::SegmentationOptions& vision,
                                      const mapping::MappingOptions& mapping,
                                      const planning::PlannerOptions& planning,
                                      const localization::LocalizerOptions& localization) {
  NavigatorOptions o;
  static_cast<NavigatorTuning&>(o) = nav;
  o.vision = vision;
  o.mapping = mapping;
  o.planning = planning;
  o.localization = localization;
  return o;
}

}  // namespace floornav::nav
