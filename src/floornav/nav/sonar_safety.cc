#include "floornav/nav/sonar_safety.h"

#include <algorithm>
#include <cmath>

namespace floornav::nav {

Expected<void> Validate(const SafetyOptions& o) {
  if (o.robot_front_m < 0 || o.robot_rear_m < 0 || !(o.robot_half_width_m > 0) ||
      o.corridor_margin_m < 0)
    return MakeError(ErrorCode::kConfig, "robot dimensions must be >= 0 (half width > 0)");
  if (!(o.stop_distance_m > 0) || o.slow_distance_m < o.stop_distance_m)
    return MakeError(ErrorCode::kConfig,
                     "need 0 < stop_distance_m <= slow_distance_m, got {} and {}",
                     o.stop_distance_m, o.slow_distance_m);
  if (o.slow_fraction < 0 || o.slow_fraction > 1)
    return MakeError(ErrorCode::kConfig, "slow_fraction must lie in [0, 1], got {}",
                     o.slow_fraction);
  if (o.speed_stop_gain_s < 0 || o.blocked_wait_s < 0 || !(o.max_scan_age_s > 0))
    return MakeError(ErrorCode::kConfig, "speed_stop_gain_s, blocked_wait_s must be >= 0");
  return {};
}

SafetyAssessment AssessScan(const robot::SonarScan& scan,
                            const std::vector<robot::SonarTransducer>& layout,
                            const SafetyOptions& options) {
  SafetyAssessment out;
  const double half_corridor = options.robot_half_width_m + options.corridor_margin_m;
  const std::size_t n = std::min(scan.ranges_m.size(), layout.size());
  const double half_beam = 0.5 * scan.beam_width_rad;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = scan.ranges_m[i];
    if (!std::isfinite(r) || r >= scan.max_range_m - 1e-6 || r <= 0.0) continue;
    const Pose2& mount = layout[i].T_base_sonar;
    for (double offset : {0.0, -half_beam, half_beam}) {
      const Point2 p = mount * Point2{r * std::cos(offset), r * std::sin(offset)};
      if (std::abs(p.y) > half_corridor) continue;
      if (p.x >= 0.0) {
        const double clearance = std::max(0.0, p.x - options.robot_front_m);
        if (clearance < out.front_clearance_m) out.front_clearance_m = clearance;
        if (clearance <= options.slow_distance_m && offset == 0.0)
          out.front_obstacles_base.push_back(p);
      } else {
        const double clearance = std::max(0.0, -p.x - options.robot_rear_m);
        out.rear_clearance_m = std::min(out.rear_clearance_m, clearance);
      }
    }
  }
  return out;
}

double ForwardSpeedLimit(double clearance_m, double current_linear_mps, double cruise_mps,
                         const SafetyOptions& options) {
  const double stop =
      options.stop_distance_m + std::max(0.0, current_linear_mps) * options.speed_stop_gain_s;
  if (clearance_m <= stop) return 0.0;
  if (clearance_m >= options.slow_distance_m) return cruise_mps;
  const double span = std::max(1e-6, options.slow_distance_m - options.stop_distance_m);
  const double f = std::clamp((clearance_m - options.stop_distance_m) / span, 0.0, 1.0);
  return cruise_mps * (options.slow_fraction + (1.0 - options.slow_fraction) * f);
}

SafetyFilterResult FilterCommand(const VelocityCommand& wanted, const SafetyAssessment& assessment,
                                 double current_linear_mps, const SafetyOptions& options) {
  SafetyFilterResult out;
  out.command = wanted;
  if (!options.enabled) return out;
  const double front_stop =
      options.stop_distance_m + std::max(0.0, current_linear_mps) * options.speed_stop_gain_s;
  const double rear_stop = options.stop_distance_m * 0.5 +
                           std::max(0.0, -current_linear_mps) * options.speed_stop_gain_s;
  out.front_blocked = assessment.front_clearance_m <= front_stop;
  out.rear_blocked = assessment.rear_clearance_m <= rear_stop;
  if (out.front_blocked && out.command.linear_mps > 0.0) out.command.linear_mps = 0.0;
  if (out.rear_blocked && out.command.linear_mps < 0.0) out.command.linear_mps = 0.0;
  return out;
}

}  // namespace floornav::nav
