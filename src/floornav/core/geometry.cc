#include "floornav/core/geometry.h"

namespace floornav {

double NormalizeAngle(double angle_rad) {
  double a = std::fmod(angle_rad + kPi, 2.0 * kPi);
  if (a < 0.0) a += 2.0 * kPi;
  return a - kPi;
}

double AngleDifference(double to_rad, double from_rad) { return NormalizeAngle(to_rad - from_rad); }

Pose2 Compose(const Pose2& T_a_b, const Pose2& T_b_c) {
  const Point2 t = Apply(T_a_b, T_b_c.translation());
  return {t.x, t.y, NormalizeAngle(T_a_b.yaw_rad + T_b_c.yaw_rad)};
}

Pose2 Inverse(const Pose2& T_a_b) {
  const double c = std::cos(T_a_b.yaw_rad);
  const double s = std::sin(T_a_b.yaw_rad);
  return {-(c * T_a_b.x + s * T_a_b.y), -(-s * T_a_b.x + c * T_a_b.y),
          NormalizeAngle(-T_a_b.yaw_rad)};
}

Point2 Apply(const Pose2& T_a_b, Point2 p_b) {
  const double c = std::cos(T_a_b.yaw_rad);
  const double s = std::sin(T_a_b.yaw_rad);
  return {c * p_b.x - s * p_b.y + T_a_b.x, s * p_b.x + c * p_b.y + T_a_b.y};
}

Pose2 Interpolate(const Pose2& a, const Pose2& b, double t) {
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y),
          NormalizeAngle(a.yaw_rad + t * AngleDifference(b.yaw_rad, a.yaw_rad))};
}

std::ostream& operator<<(std::ostream& os, Point2 p) {
  return os << "(" << p.x << ", " << p.y << ")";
}

std::ostream& operator<<(std::ostream& os, const Pose2& p) {
  return os << "(" << p.x << ", " << p.y << ", " << p.yaw_rad << " rad)";
}

}  // namespace floornav
