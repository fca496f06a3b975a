#include "floornav/robot/robot_model.h"

#include <algorithm>
#include <cmath>

namespace floornav::robot {

namespace {

Expected<void> Positive(double value, const char* name) {
  if (value > 0 && std::isfinite(value)) return {};
  return MakeError(ErrorCode::kConfig, "{} must be > 0, got {}", name, value);
}

Expected<void> NonNegative(double value, const char* name) {
  if (value >= 0 && std::isfinite(value)) return {};
  return MakeError(ErrorCode::kConfig, "{} must be >= 0, got {}", name, value);
}

// Prefixes a nested section's error with the section name.
Expected<void> In(const char* section, Expected<void> status) {
  if (status) return status;
  return MakeError(status.error().code, "{}.{}", section, status.error().message);
}

}  // namespace

Expected<void> Validate(const Footprint& f) {
  if (auto ok = NonNegative(f.front_m, "front_m"); !ok) return ok;
  if (auto ok = NonNegative(f.rear_m, "rear_m"); !ok) return ok;
  if (!(f.front_m + f.rear_m > 0))
    return MakeError(ErrorCode::kConfig, "front_m + rear_m must be > 0 (a body with a length)");
  return Positive(f.half_width_m, "half_width_m");
}

Expected<void> Validate(const SonarRing& s) {
  for (const Pose2& p : s.poses) {
    if (!IsFinite(p)) return MakeError(ErrorCode::kConfig, "poses: every pose must be finite");
  }
  if (!(s.beam_width_rad > 0 && s.beam_width_rad < kPi))
    return MakeError(ErrorCode::kConfig, "beam_width_rad must be in (0, pi), got {}",
                     s.beam_width_rad);
  if (auto ok = NonNegative(s.min_range_m, "min_range_m"); !ok) return ok;
  if (!(s.max_range_m > s.min_range_m && std::isfinite(s.max_range_m)))
    return MakeError(ErrorCode::kConfig, "max_range_m must be > min_range_m ({}), got {}",
                     s.min_range_m, s.max_range_m);
  return {};
}

Expected<void> Validate(const CameraMount& m) {
  if (!(m.height_m > 0)) return MakeError(ErrorCode::kConfig, "height_m must be > 0");
  if (!(m.pitch_rad > -kPi / 2 && m.pitch_rad < kPi / 2))
    return MakeError(ErrorCode::kConfig, "pitch_rad must be in (-pi/2, pi/2)");
  return {};
}

Expected<void> Validate(const RobotModel& m) {
  if (auto ok = In("footprint", Validate(m.footprint)); !ok) return ok;
  if (auto ok = Positive(m.wheel_base_m, "wheel_base_m"); !ok) return ok;
  if (auto ok = Positive(m.wheel_radius_m, "wheel_radius_m"); !ok) return ok;
  if (auto ok = Positive(m.body_height_m, "body_height_m"); !ok) return ok;
  if (auto ok = In("sonar", Validate(m.sonar)); !ok) return ok;
  if (auto ok = In("camera_mount", Validate(m.camera_mount)); !ok) return ok;
  return NonNegative(m.planning_clearance_m, "planning_clearance_m");
}

double BodyWidthM(const Footprint& f) { return 2 * f.half_width_m; }

double PlanningWidthM(const RobotModel& m) {
  return BodyWidthM(m.footprint) + m.planning_clearance_m;
}

double BoundingRadiusM(const Footprint& f) {
  return std::hypot(std::max(f.front_m, f.rear_m), f.half_width_m);
}

std::vector<Point2> FootprintCorners(const Footprint& f) {
  return {{f.front_m, -f.half_width_m},
          {f.front_m, f.half_width_m},
          {-f.rear_m, f.half_width_m},
          {-f.rear_m, -f.half_width_m}};
}

}  // namespace floornav::robot
