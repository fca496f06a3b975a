// The path follower for a differential drive (DESIGN §5): turn in place when the heading error
// is large, otherwise drive and steer toward a look-ahead point on the polyline (pure pursuit),
// within speed and acceleration limits, slowing down for the goal and for near obstacles.
//
// The end of the path: the speed follows a braking profile at approach_decel_mps2 that reaches
// reached_speed_mps on the goal tolerance circle; inside it the robot brakes at the same rate
// (straight) until it is no faster than reached_speed_mps, and only then is the position
// reached (the stop that follows is a step of at most reached_speed_mps: with the defaults,
// within approach_decel_mps2 at a 0.1 s cycle).
//
// Pure computation: the caller passes the pose, the time step and the last command; no state is
// hidden except the follower's progress along the path and the turn-in-place hysteresis.
#pragma once

#include <optional>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/nav/types.h"

namespace floornav::nav {

struct FollowerOptions {
  double max_linear_mps = 0.45;        // cruise speed
  double min_linear_mps = 0.05;        // slowest forward speed while driving (no stalling)
  double max_angular_radps = 1.0;      // yaw-rate limit
  double max_linear_accel_mps2 = 0.6;  // speed-up limit (braking for safety is not limited)
  double max_angular_accel_radps2 = 3.0;
  double lookahead_m = 0.35;             // pure-pursuit distance along the path
  double turn_in_place_rad = 0.75;       // heading error above which the robot turns in place
  double resume_driving_rad = 0.2;       // ... until the error is below this (hysteresis)
  double turn_gain = 2.0;                // yaw rate per rad of heading error when turning
  double goal_tolerance_m = 0.15;        // position reached within this distance
  double goal_yaw_tolerance_rad = 0.12;  // then the goal heading (when one is given)
  double approach_decel_mps2 = 0.5;      // braking limit into the goal (the speed profile's a)
  // Reached is declared within goal_tolerance_m at this forward speed or slower.
  double reached_speed_mps = 0.05;
};
Expected<void> Validate(const FollowerOptions& o);

template <class V>
void VisitFields(FollowerOptions& o, V& v) {
  v("max_linear_mps", o.max_linear_mps);
  v("min_linear_mps", o.min_linear_mps);
  v("max_angular_radps", o.max_angular_radps);
  v("max_linear_accel_mps2", o.max_linear_accel_mps2);
  v("max_angular_accel_radps2", o.max_angular_accel_radps2);
  v("lookahead_m", o.lookahead_m);
  v("turn_in_place_rad", o.turn_in_place_rad);
  v("resume_driving_rad", o.resume_driving_rad);
  v("turn_gain", o.turn_gain);
  v("goal_tolerance_m", o.goal_tolerance_m);
  v("goal_yaw_tolerance_rad", o.goal_yaw_tolerance_rad);
  v("approach_decel_mps2", o.approach_decel_mps2);
  v("reached_speed_mps", o.reached_speed_mps);
}

struct FollowerOutput {
  VelocityCommand command;
  bool turning_in_place = false;
  bool position_reached = false;  // within goal_tolerance_m of the last waypoint, slow enough
  bool done = false;              // position reached and (if given) heading aligned
  double cross_track_m = 0.0;     // distance from the robot to the path
  double remaining_m = 0.0;       // path length left from the robot's projection
  Point2 lookahead_point;         // where the robot steers, map frame
};

// Arc length of a polyline.
double PolylineLength(const std::vector<Point2>& path);
// The closest point of `path` to `p`, searched from segment `from_segment` on; returns the
// segment index, the parameter t in [0, 1] and the distance.
struct PathProjection {
  std::size_t segment = 0;
  double t = 0.0;
  double distance_m = 0.0;
  Point2 point;
};
PathProjection ProjectOntoPath(const std::vector<Point2>& path, Point2 p,
                               std::size_t from_segment = 0);
// Length of `path` from a projection to its end.
double RemainingLength(const std::vector<Point2>& path, const PathProjection& projection);

class PathFollower {
 public:
  explicit PathFollower(FollowerOptions options = {});

  // A new path (map frame, >= 1 point; the robot is near its first point) and optional goal yaw.
  void SetPath(std::vector<Point2> path, std::optional<double> goal_yaw_rad = std::nullopt);
  void Clear();
  bool HasPath() const { return !path_.empty(); }
  const std::vector<Point2>& path() const { return path_; }

  // One control step. `speed_limit_mps` caps the forward speed (sonar slow-down; 0 stops);
  // `last` is the command sent in the previous step (acceleration limits apply to it).
  FollowerOutput Step(const Pose2& T_map_base, double dt_s, const VelocityCommand& last,
                      double speed_limit_mps);

  const FollowerOptions& options() const { return options_; }

 private:
  FollowerOptions options_;
  std::vector<Point2> path_;
  std::optional<double> goal_yaw_rad_;
  std::size_t segment_ = 0;
  bool turning_ = false;
  bool position_reached_ = false;
};

// The fastest forward speed `to_end_m` from the end of a path for a controller stepping every
// dt_s: the braking profile at approach_decel_mps2 that ends at reached_speed_mps on the goal
// tolerance circle, taken at the distance left after this step's travel, so that following it
// slows by at most approach_decel_mps2 * dt_s a step (dt_s = 0: the continuous profile).
double ApproachSpeedLimit(const FollowerOptions& o, double to_end_m, double dt_s);

// Limits a change of command to the acceleration limits over dt; decelerations toward zero are
// always allowed in full (safety stops must not be delayed).
VelocityCommand LimitAcceleration(const VelocityCommand& wanted, const VelocityCommand& last,
                                  double dt_s, double max_linear_accel_mps2,
                                  double max_angular_accel_radps2);

}  // namespace floornav::nav
