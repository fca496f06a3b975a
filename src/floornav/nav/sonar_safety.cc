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
  if (!(o.sweep_margin_m >= 0) || !(o.sweep_horizon_s > 0) || !(o.sweep_range_m > 0) ||
      !(o.escape_mps > 0))
    return MakeError(ErrorCode::kConfig,
                     "sweep_margin_m must be >= 0, sweep_horizon_s, sweep_range_m and escape_mps "
                     "> 0, got {}, {}, {}, {}",
                     o.sweep_margin_m, o.sweep_horizon_s, o.sweep_range_m, o.escape_mps);
  if (!(o.stall_time_s >= 0) || !std::isfinite(o.stall_time_s))
    return MakeError(ErrorCode::kConfig, "stall_time_s must be >= 0 (0: off), got {}",
                     o.stall_time_s);
  if (!(o.echo_memory_s >= 0) || !std::isfinite(o.echo_memory_s) || !(o.echo_memory_range_m > 0) ||
      !std::isfinite(o.echo_memory_range_m))
    return MakeError(ErrorCode::kConfig,
                     "echo_memory_s must be >= 0 (0: off) and echo_memory_range_m > 0, got {} and "
                     "{}",
                     o.echo_memory_s, o.echo_memory_range_m);
  if (!(o.give_way_s >= 0) || !std::isfinite(o.give_way_s) || !(o.mover_shift_m > 0) ||
      !std::isfinite(o.mover_shift_m) || !(o.mover_window_s > 0) ||
      !std::isfinite(o.mover_window_s))
    return MakeError(ErrorCode::kConfig,
                     "give_way_s must be >= 0 (0: off), mover_shift_m and mover_window_s > 0, got "
                     "{}, {} and {}",
                     o.give_way_s, o.mover_shift_m, o.mover_window_s);
  return {};
}

namespace {

// The echo points of one scan (base_link): beam centre and both cone edges at the range.
template <class F>
void ForEachEchoPoint(const robot::SonarScan& scan,
                      const std::vector<robot::SonarTransducer>& layout, F&& f) {
  const std::size_t n = std::min(scan.ranges_m.size(), layout.size());
  const double half_beam = 0.5 * scan.beam_width_rad;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = scan.ranges_m[i];
    if (!std::isfinite(r) || r >= scan.max_range_m - 1e-6 || r <= 0.0) continue;
    for (double offset : {0.0, -half_beam, half_beam})
      f(layout[i].T_base_sonar * Point2{r * std::cos(offset), r * std::sin(offset)}, offset);
  }
}

// Whether one of the scan's cones sees through `p_base`: inside the cone, beyond the minimum
// range and more than `gap_m` short of that cone's echo (the whole range when nothing echoed).
// `T_sonar_base`: the inverse mount poses, one per transducer of the scan.
bool SeenThrough(Point2 p_base, const robot::SonarScan& scan,
                 const std::vector<Pose2>& T_sonar_base, double gap_m) {
  const double half_beam = 0.5 * scan.beam_width_rad;
  for (std::size_t i = 0; i < T_sonar_base.size(); ++i) {
    const double r = scan.ranges_m[i];
    if (!std::isfinite(r) || r <= 0.0) continue;
    const Point2 q = T_sonar_base[i] * p_base;
    const double d = Norm(q);
    if (d <= scan.min_range_m || d >= r - gap_m) continue;
    if (std::abs(std::atan2(q.y, q.x)) <= half_beam + 1e-9) return true;  // edges included
  }
  return false;
}

}  // namespace

SafetyAssessment AssessScan(const robot::SonarScan& scan,
                            const std::vector<robot::SonarTransducer>& layout,
                            const SafetyOptions& options) {
  SafetyAssessment out;
  const double half_corridor = options.robot_half_width_m + options.corridor_margin_m;
  ForEachEchoPoint(scan, layout, [&](Point2 p, double offset) {
    if (Norm(p) <= options.sweep_range_m) out.near_points_base.push_back(p);
    if (std::abs(p.y) > half_corridor) return;
    if (p.x >= 0.0) {
      const double clearance = std::max(0.0, p.x - options.robot_front_m);
      if (clearance < out.front_clearance_m) out.front_clearance_m = clearance;
      if (clearance <= options.slow_distance_m)
        (offset == 0.0 ? out.front_obstacles_base : out.front_edge_obstacles_base).push_back(p);
    } else {
      const double clearance = std::max(0.0, -p.x - options.robot_rear_m);
      out.rear_clearance_m = std::min(out.rear_clearance_m, clearance);
    }
  });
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

double FootprintDistance(Point2 p, const SafetyOptions& o) {
  const double dx = std::max(p.x - o.robot_front_m, -o.robot_rear_m - p.x);
  const double dy = std::abs(p.y) - o.robot_half_width_m;
  if (dx <= 0.0 && dy <= 0.0) return std::max(dx, dy);
  return std::hypot(std::max(dx, 0.0), std::max(dy, 0.0));
}

bool SweepCollides(const VelocityCommand& command, const std::vector<Point2>& points_base,
                   const SafetyOptions& options) {
  return SweepHit(command, points_base, options).has_value();
}

std::optional<Point2> SweepHit(const VelocityCommand& command,
                               const std::vector<Point2>& points_base, const SafetyOptions& o) {
  if (points_base.empty()) return std::nullopt;
  if (command.linear_mps == 0.0 && command.angular_radps == 0.0) return std::nullopt;
  // Steps of at most 1 cm of travel and 0.05 rad of turn (a corner 0.32 m out moves 1.6 cm).
  const double travel = std::abs(command.linear_mps) * o.sweep_horizon_s;
  const double turn = std::abs(command.angular_radps) * o.sweep_horizon_s;
  const int steps =
      std::clamp(static_cast<int>(std::ceil(std::max(travel / 0.01, turn / 0.05))), 1, 200);
  const double dt = o.sweep_horizon_s / steps;
  std::vector<double> d0(points_base.size());
  for (std::size_t i = 0; i < points_base.size(); ++i) d0[i] = FootprintDistance(points_base[i], o);
  for (int k = 1; k <= steps; ++k) {
    // Exact arc of a constant command.
    const double t = k * dt;
    const double th = command.angular_radps * t;
    Point2 xy;
    if (std::abs(command.angular_radps) < 1e-9) {
      xy = {command.linear_mps * t, 0.0};
    } else {
      const double r = command.linear_mps / command.angular_radps;
      xy = {r * std::sin(th), r * (1.0 - std::cos(th))};
    }
    const Pose2 inv = Inverse(Pose2{xy.x, xy.y, th});
    for (std::size_t i = 0; i < points_base.size(); ++i) {
      const double d = FootprintDistance(inv * points_base[i], o);
      if (d < o.sweep_margin_m && d < d0[i] - 1e-3) return points_base[i];
    }
  }
  return std::nullopt;
}

void EchoMemory::Add(const robot::SonarScan& scan,
                     const std::vector<robot::SonarTransducer>& layout, const Pose2& T_odom_base,
                     double time_s) {
  constexpr double kSeeThroughGapM = 0.05, kCellM = 0.02;
  const Pose2 T_base_odom = Inverse(T_odom_base);
  std::vector<Pose2> T_sonar_base(std::min(scan.ranges_m.size(), layout.size()));
  for (std::size_t i = 0; i < T_sonar_base.size(); ++i)
    T_sonar_base[i] = Inverse(layout[i].T_base_sonar);
  for (auto it = points_.begin(); it != points_.end();) {
    const Point2 p_base = T_base_odom * it->second.p_odom;
    const bool old = time_s - it->second.time_s > options_.echo_memory_s;
    if (old || Norm(p_base) > options_.echo_memory_range_m ||
        SeenThrough(p_base, scan, T_sonar_base, kSeeThroughGapM))
      it = points_.erase(it);
    else
      ++it;
  }
  ForEachEchoPoint(scan, layout, [&](Point2 p_base, double) {
    if (Norm(p_base) > options_.echo_memory_range_m) return;
    const Point2 p = T_odom_base * p_base;
    const std::pair<std::int64_t, std::int64_t> key{
        static_cast<std::int64_t>(std::floor(p.x / kCellM)),
        static_cast<std::int64_t>(std::floor(p.y / kCellM))};
    points_[key] = {p, time_s};
  });
}

void EchoMemory::AppendNear(const Pose2& T_odom_base, double time_s,
                            std::vector<Point2>& out) const {
  const Pose2 T_base_odom = Inverse(T_odom_base);
  for (const auto& [key, echo] : points_) {
    if (time_s - echo.time_s > options_.echo_memory_s) continue;
    const Point2 p = T_base_odom * echo.p_odom;
    if (Norm(p) <= options_.sweep_range_m) out.push_back(p);
  }
}

}  // namespace floornav::nav
