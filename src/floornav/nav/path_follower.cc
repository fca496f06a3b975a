#include "floornav/nav/path_follower.h"

#include <algorithm>
#include <cmath>

namespace floornav::nav {

std::string_view ToString(Mode mode) {
  switch (mode) {
    case Mode::kIdle:
      return "idle";
    case Mode::kGoTo:
      return "go-to";
    case Mode::kExplore:
      return "explore";
    case Mode::kReturnHome:
      return "return-home";
    case Mode::kPaused:
      return "paused";
    case Mode::kLocalizing:
      return "localizing";
    case Mode::kRecovering:
      return "recovering";
    case Mode::kReached:
      return "reached";
    case Mode::kFailed:
      return "failed";
  }
  return "unknown";
}

Expected<void> Validate(const FollowerOptions& o) {
  if (!(o.max_linear_mps > 0) || !(o.max_angular_radps > 0))
    return MakeError(ErrorCode::kConfig, "max_linear_mps and max_angular_radps must be > 0");
  if (o.min_linear_mps < 0 || o.min_linear_mps > o.max_linear_mps)
    return MakeError(ErrorCode::kConfig, "min_linear_mps must lie in [0, max_linear_mps]");
  if (!(o.max_linear_accel_mps2 > 0) || !(o.max_angular_accel_radps2 > 0))
    return MakeError(ErrorCode::kConfig, "acceleration limits must be > 0");
  if (!(o.lookahead_m > 0)) return MakeError(ErrorCode::kConfig, "lookahead_m must be > 0");
  if (!(o.resume_driving_rad > 0) || o.resume_driving_rad > o.turn_in_place_rad)
    return MakeError(ErrorCode::kConfig,
                     "resume_driving_rad must lie in (0, turn_in_place_rad], got {} and {}",
                     o.resume_driving_rad, o.turn_in_place_rad);
  if (!(o.turn_gain > 0) || !(o.goal_tolerance_m > 0) || !(o.goal_yaw_tolerance_rad > 0) ||
      !(o.approach_decel_mps2 > 0))
    return MakeError(ErrorCode::kConfig,
                     "turn_gain, goal tolerances and approach_decel_mps2 must be > 0");
  if (!(o.reached_speed_mps > 0) || o.reached_speed_mps > o.max_linear_mps)
    return MakeError(ErrorCode::kConfig, "reached_speed_mps must lie in (0, max_linear_mps]");
  return {};
}

double PolylineLength(const std::vector<Point2>& path) {
  double length = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) length += Distance(path[i - 1], path[i]);
  return length;
}

PathProjection ProjectOntoPath(const std::vector<Point2>& path, Point2 p,
                               std::size_t from_segment) {
  PathProjection best;
  if (path.empty()) return best;
  if (path.size() == 1) {
    best.point = path[0];
    best.distance_m = Distance(p, path[0]);
    return best;
  }
  best.distance_m = std::numeric_limits<double>::infinity();
  for (std::size_t i = std::min(from_segment, path.size() - 2); i + 1 < path.size(); ++i) {
    const Point2 a = path[i];
    const Point2 d = path[i + 1] - a;
    const double len2 = SquaredNorm(d);
    const double t = len2 > 0 ? std::clamp(Dot(p - a, d) / len2, 0.0, 1.0) : 0.0;
    const Point2 q = a + t * d;
    const double dist = Distance(p, q);
    // Ties go to the later segment, so a robot at a vertex moves on.
    if (dist <= best.distance_m + 1e-9) {
      best = {i, t, dist, q};
    }
  }
  return best;
}

double RemainingLength(const std::vector<Point2>& path, const PathProjection& projection) {
  if (path.size() < 2) return path.empty() ? 0.0 : 0.0;
  double length = Distance(projection.point, path[projection.segment + 1]);
  for (std::size_t i = projection.segment + 2; i < path.size(); ++i)
    length += Distance(path[i - 1], path[i]);
  return length;
}

namespace {

// The point `distance_m` further along the path from a projection (the end if beyond).
Point2 PointAhead(const std::vector<Point2>& path, const PathProjection& projection,
                  double distance_m) {
  if (path.size() < 2) return path.empty() ? Point2{} : path[0];
  Point2 from = projection.point;
  for (std::size_t i = projection.segment + 1; i < path.size(); ++i) {
    const double seg = Distance(from, path[i]);
    if (seg >= distance_m && seg > 0) return from + (distance_m / seg) * (path[i] - from);
    distance_m -= seg;
    from = path[i];
  }
  return path.back();
}

double ApproachOneAxis(double wanted, double last, double max_step) {
  // Moving toward zero (or across it to zero) is always allowed.
  if (wanted == 0.0 || (wanted * last >= 0.0 && std::abs(wanted) <= std::abs(last))) return wanted;
  const double start = (wanted * last < 0.0) ? 0.0 : last;
  return std::clamp(wanted, start - max_step, start + max_step);
}

}  // namespace

double ApproachSpeedLimit(const FollowerOptions& o, double to_end_m, double dt_s) {
  // v^2 = vr^2 + 2 a (d - tol - v dt), solved for v >= 0.
  const double braking_m = std::max(0.0, to_end_m - o.goal_tolerance_m);
  const double a_dt = o.approach_decel_mps2 * std::max(dt_s, 0.0);
  return -a_dt + std::sqrt(a_dt * a_dt + o.reached_speed_mps * o.reached_speed_mps +
                           2.0 * o.approach_decel_mps2 * braking_m);
}

namespace {
// One step of braking toward a standstill at `rate` per second (never past zero).
double BrakeToward0(double value, double rate, double dt_s) {
  const double step = rate * std::max(dt_s, 0.0);
  return std::abs(value) <= step ? 0.0 : value - std::copysign(step, value);
}
}  // namespace

VelocityCommand LimitAcceleration(const VelocityCommand& wanted, const VelocityCommand& last,
                                  double dt_s, double max_linear_accel_mps2,
                                  double max_angular_accel_radps2) {
  const double dt = std::max(dt_s, 0.0);
  return {ApproachOneAxis(wanted.linear_mps, last.linear_mps, max_linear_accel_mps2 * dt),
          ApproachOneAxis(wanted.angular_radps, last.angular_radps, max_angular_accel_radps2 * dt)};
}

PathFollower::PathFollower(FollowerOptions options) : options_(options) {}

void PathFollower::SetPath(std::vector<Point2> path, std::optional<double> goal_yaw_rad) {
  path_ = std::move(path);
  goal_yaw_rad_ = goal_yaw_rad;
  segment_ = 0;
  position_reached_ = false;
}

void PathFollower::Clear() {
  path_.clear();
  goal_yaw_rad_.reset();
  segment_ = 0;
  turning_ = false;
  position_reached_ = false;
}

FollowerOutput PathFollower::Step(const Pose2& T_map_base, double dt_s, const VelocityCommand& last,
                                  double speed_limit_mps) {
  FollowerOutput out;
  if (path_.empty()) {
    out.command = LimitAcceleration({}, last, dt_s, options_.max_linear_accel_mps2,
                                    options_.max_angular_accel_radps2);
    return out;
  }
  const Point2 position = T_map_base.translation();
  const PathProjection projection = ProjectOntoPath(path_, position, segment_);
  segment_ = projection.segment;
  out.cross_track_m = projection.distance_m;
  out.remaining_m = RemainingLength(path_, projection);
  const double to_end_m = Distance(position, path_.back());

  if (!position_reached_ && to_end_m <= options_.goal_tolerance_m &&
      std::abs(last.linear_mps) > options_.reached_speed_mps) {
    // Inside the tolerance but still fast: brake straight at the approach rate.
    out.lookahead_point = path_.back();
    out.command = {BrakeToward0(last.linear_mps, options_.approach_decel_mps2, dt_s),
                   BrakeToward0(last.angular_radps, options_.max_angular_accel_radps2, dt_s)};
    return out;
  }
  if (position_reached_ || to_end_m <= options_.goal_tolerance_m) {
    position_reached_ = true;
    out.position_reached = true;
    out.lookahead_point = path_.back();
    if (!goal_yaw_rad_) {
      out.done = true;
      return out;  // zero command: stop
    }
    const double error = AngleDifference(*goal_yaw_rad_, T_map_base.yaw_rad);
    if (std::abs(error) <= options_.goal_yaw_tolerance_rad) {
      out.done = true;
      return out;
    }
    out.turning_in_place = true;
    const double w = std::clamp(options_.turn_gain * error, -options_.max_angular_radps,
                                options_.max_angular_radps);
    out.command = LimitAcceleration({0.0, w}, last, dt_s, options_.max_linear_accel_mps2,
                                    options_.max_angular_accel_radps2);
    return out;
  }

  const Point2 target = PointAhead(path_, projection, options_.lookahead_m);
  out.lookahead_point = target;
  const Point2 target_base = Inverse(T_map_base) * target;
  const double distance = Norm(target_base);
  const double heading_error = distance > 1e-9 ? std::atan2(target_base.y, target_base.x) : 0.0;

  if (turning_) {
    if (std::abs(heading_error) < options_.resume_driving_rad) turning_ = false;
  } else if (std::abs(heading_error) > options_.turn_in_place_rad) {
    turning_ = true;
  }

  VelocityCommand wanted;
  if (turning_) {
    out.turning_in_place = true;
    wanted.angular_radps = std::clamp(options_.turn_gain * heading_error,
                                      -options_.max_angular_radps, options_.max_angular_radps);
  } else {
    double v = options_.max_linear_mps;
    // Slow for the end of the path and for the heading error (sharper turns, slower).
    v = std::min(v, ApproachSpeedLimit(options_, to_end_m, dt_s));
    v *= std::max(0.0, std::cos(heading_error));
    v = std::max(v, options_.min_linear_mps);
    v = std::min(v, std::max(0.0, speed_limit_mps));
    // Pure pursuit: curvature of the arc through the look-ahead point.
    const double curvature = distance > 1e-9 ? 2.0 * target_base.y / (distance * distance) : 0.0;
    double w = curvature * v;
    if (std::abs(w) > options_.max_angular_radps) {
      // Keep the curvature: slow down rather than leave the arc.
      v *= options_.max_angular_radps / std::abs(w);
      w = std::copysign(options_.max_angular_radps, w);
    }
    if (v <= 1e-6) {
      // Stopped by the speed limit: still face the target so the robot keeps looking.
      w = std::clamp(options_.turn_gain * heading_error, -options_.max_angular_radps,
                     options_.max_angular_radps);
      v = 0.0;
    }
    wanted = {v, w};
  }
  out.command = LimitAcceleration(wanted, last, dt_s, options_.max_linear_accel_mps2,
                                  options_.max_angular_accel_radps2);
  return out;
}

}  // namespace floornav::nav
