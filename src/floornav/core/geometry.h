// Planar geometry in SI units: points, poses and rigid transforms of the floor plane.
//
// Frames follow REP-103/105 (x forward, y left, yaw counter-clockwise). Transforms are named
// T_<to>_<from>, so `T_map_base * p_base` is a point in the map frame and the inner frame names
// cancel: T_map_odom * T_odom_base == T_map_base.
#pragma once

#include <cmath>
#include <numbers>
#include <ostream>

namespace floornav {

inline constexpr double kPi = std::numbers::pi;

// Wraps an angle to [-pi, pi).
double NormalizeAngle(double angle_rad);
// The signed smallest rotation from `from_rad` to `to_rad`, in [-pi, pi).
double AngleDifference(double to_rad, double from_rad);
constexpr double DegToRad(double deg) { return deg * kPi / 180.0; }
constexpr double RadToDeg(double rad) { return rad * 180.0 / kPi; }

struct Point2 {
  double x = 0.0;
  double y = 0.0;

  Point2& operator+=(Point2 o) {
    x += o.x;
    y += o.y;
    return *this;
  }
  Point2& operator-=(Point2 o) {
    x -= o.x;
    y -= o.y;
    return *this;
  }
  friend Point2 operator+(Point2 a, Point2 b) { return {a.x + b.x, a.y + b.y}; }
  friend Point2 operator-(Point2 a, Point2 b) { return {a.x - b.x, a.y - b.y}; }
  friend Point2 operator-(Point2 a) { return {-a.x, -a.y}; }
  friend Point2 operator*(double s, Point2 a) { return {s * a.x, s * a.y}; }
  friend Point2 operator*(Point2 a, double s) { return {s * a.x, s * a.y}; }
  friend Point2 operator/(Point2 a, double s) { return {a.x / s, a.y / s}; }
  friend bool operator==(Point2 a, Point2 b) = default;
};

inline double Dot(Point2 a, Point2 b) { return a.x * b.x + a.y * b.y; }
inline double Cross(Point2 a, Point2 b) { return a.x * b.y - a.y * b.x; }
inline double Norm(Point2 a) { return std::hypot(a.x, a.y); }
inline double SquaredNorm(Point2 a) { return a.x * a.x + a.y * a.y; }
inline double Distance(Point2 a, Point2 b) { return Norm(a - b); }
inline bool IsFinite(Point2 p) { return std::isfinite(p.x) && std::isfinite(p.y); }

// A rigid transform of the plane: rotate by yaw_rad, then translate by (x, y). Read as a pose it
// is the pose of the inner frame expressed in the outer frame.
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double yaw_rad = 0.0;

  Point2 translation() const { return {x, y}; }
  friend bool operator==(const Pose2& a, const Pose2& b) = default;
};
using Transform2 = Pose2;

inline bool IsFinite(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw_rad);
}

// T_a_c = T_a_b * T_b_c.
Pose2 Compose(const Pose2& T_a_b, const Pose2& T_b_c);
Pose2 Inverse(const Pose2& T_a_b);
Point2 Apply(const Pose2& T_a_b, Point2 p_b);
// Linear interpolation of the translation and shortest-arc interpolation of the yaw; t in [0,1].
Pose2 Interpolate(const Pose2& a, const Pose2& b, double t);

inline Pose2 operator*(const Pose2& T_a_b, const Pose2& T_b_c) { return Compose(T_a_b, T_b_c); }
inline Point2 operator*(const Pose2& T_a_b, Point2 p_b) { return Apply(T_a_b, p_b); }

std::ostream& operator<<(std::ostream& os, Point2 p);
std::ostream& operator<<(std::ostream& os, const Pose2& p);

}  // namespace floornav
