// Sonar safety (DESIGN §5): the camera sees only ahead and obstacles are grown by half the robot
// width only, so frontal collisions and people are the sonar's job.
//
// Each echo becomes points in base_link (beam centre and both cone edges at the measured range).
// A point inside the robot's forward corridor (|y| <= half width + margin) closer than the stop
// distance in front of the robot blocks forward motion; the same behind blocks backing up.
// Turning in place is always allowed, so a stop never deadlocks the robot. Between the stop and
// the slow-down distance the forward speed limit falls linearly.
//
// Sweep guard: the corridor says nothing about the body's corners when the robot turns (the rear
// corners of a Pioneer sweep a 0.32 m circle around the axle). SweepCollides() moves the
// rectangular footprint along a command for a short horizon and reports whether it comes closer
// than sweep_margin_m to any nearby obstacle point (sonar echoes, mapped obstacle cells) that it
// is not already moving away from; the navigator then picks another command (turn the other
// way, edge forward or back) instead of pushing a corner into a wall.
//
// Echo memory: close to the body the ring's cones leave gaps (a 5 cm table leg at a front corner
// lies in none of the 16 cones of a Pioneer), so what the sonar saw on the way in is gone from
// the scan by the time a corner reaches it. EchoMemory keeps the echo points of the last
// echo_memory_s in the odometry frame for the sweep guard; a point is forgotten when it is that
// old, or as soon as a cone of a newer scan looks through it (the person has walked on).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/nav/types.h"
#include "floornav/robot/robot_base.h"

namespace floornav::nav {

struct SafetyOptions {
  bool enabled = true;
  // The footprint; in floornav's configuration derived from robot.footprint (app/config.h).
  double robot_front_m = 0.21;       // base_link origin to the front bumper
  double robot_rear_m = 0.26;        // ... to the rear bumper
  double robot_half_width_m = 0.19;  // half the body width
  double corridor_margin_m = 0.06;   // extra width of the corridor that must stay clear
  double stop_distance_m = 0.35;     // bumper to echo: forward motion stops below this
  double slow_distance_m = 1.0;      // speed limit falls from full here to slow_fraction at stop
  double slow_fraction = 0.25;       // fraction of the cruise speed just outside the stop zone
  double speed_stop_gain_s = 0.4;    // stop distance grows by speed * this (braking, latency)
  double blocked_wait_s = 2.5;       // a block lasting longer marks the obstacle into the map
  double max_scan_age_s = 0.5;       // older scans are ignored (and the robot slows down)
  bool sweep_guard = true;           // check every command's swept footprint (see above)
  double sweep_margin_m = 0.04;      // the footprint must stay this far from obstacle points
  double sweep_horizon_s = 0.6;      // ... while following the command for this long
  double sweep_range_m = 0.9;        // obstacle points farther than this from the axle: ignored
  double escape_mps = 0.08;          // speed of the small forward / backward escape moves
  // Forward motion commanded (above 0.1 m/s) while the odometry reads under 0.02 m/s for this
  // long: the body touches something the sonar does not see (a thin leg beside its forward
  // corridor). The robot stops, marks the bumper's width ahead into the map for the sonar
  // marks' lifetime and backs off (0 = off).
  double stall_time_s = 0.5;
  // Echo memory (see above): seconds an echo point stays in the sweep guard's view (0 = only
  // the current scan), and how far from the axle points are kept (they come closer as the
  // robot drives on).
  double echo_memory_s = 3.0;
  double echo_memory_range_m = 1.5;
  // Giving way to a mover: when a block has lasted blocked_wait_s (or during a back-off) and
  // the front echo has come more than mover_shift_m towards the robot's rear along the heading
  // within the last mover_window_s (a person walking into the robot, or following it as it
  // backs away; compared at the same heading, the base nearly still), the robot stands still,
  // without turn or escape move, for up to give_way_s (or until the front clears) before it marks
  // the obstacle and backs off. A person the robot keeps edging towards never gets past it,
  // and one following each back-off along a corridor leaves the robot stuck
  // (docs/design-notes-nav.md).
  // Once a block (0 = off).
  double give_way_s = 7.0;
  double mover_shift_m = 0.08;
  double mover_window_s = 2.5;
};
Expected<void> Validate(const SafetyOptions& o);

template <class V>
void VisitFields(SafetyOptions& o, V& v) {
  v("enabled", o.enabled);
  v("robot_front_m", o.robot_front_m);
  v("robot_rear_m", o.robot_rear_m);
  v("robot_half_width_m", o.robot_half_width_m);
  v("corridor_margin_m", o.corridor_margin_m);
  v("stop_distance_m", o.stop_distance_m);
  v("slow_distance_m", o.slow_distance_m);
  v("slow_fraction", o.slow_fraction);
  v("speed_stop_gain_s", o.speed_stop_gain_s);
  v("blocked_wait_s", o.blocked_wait_s);
  v("max_scan_age_s", o.max_scan_age_s);
  v("sweep_guard", o.sweep_guard);
  v("sweep_margin_m", o.sweep_margin_m);
  v("sweep_horizon_s", o.sweep_horizon_s);
  v("sweep_range_m", o.sweep_range_m);
  v("escape_mps", o.escape_mps);
  v("stall_time_s", o.stall_time_s);
  v("echo_memory_s", o.echo_memory_s);
  v("echo_memory_range_m", o.echo_memory_range_m);
  v("give_way_s", o.give_way_s);
  v("mover_shift_m", o.mover_shift_m);
  v("mover_window_s", o.mover_window_s);
}

struct SafetyAssessment {
  // Free distance ahead / behind along the corridor (bumper to nearest echo), infinity if clear.
  double front_clearance_m = std::numeric_limits<double>::infinity();
  double rear_clearance_m = std::numeric_limits<double>::infinity();
  // Echo points (base_link) inside the forward corridor within slow_distance_m: beam centres,
  // and the cone edges' points (where the echo may also lie) apart.
  std::vector<Point2> front_obstacles_base;
  std::vector<Point2> front_edge_obstacles_base;
  // Every echo point (beam centre and cone edges, base_link) within sweep_range_m of the axle.
  std::vector<Point2> near_points_base;
};

// Evaluates one scan against the layout (ranges.size() may be smaller than the layout).
SafetyAssessment AssessScan(const robot::SonarScan& scan,
                            const std::vector<robot::SonarTransducer>& layout,
                            const SafetyOptions& options);

// The forward speed cap for a clearance (0 inside the stop zone, given the current speed).
double ForwardSpeedLimit(double clearance_m, double current_linear_mps, double cruise_mps,
                         const SafetyOptions& options);

// Clamps a command: no forward motion when the front is blocked, no backward motion when the
// rear is; turning in place is always kept.
struct SafetyFilterResult {
  VelocityCommand command;
  bool front_blocked = false;
  bool rear_blocked = false;
};
SafetyFilterResult FilterCommand(const VelocityCommand& wanted, const SafetyAssessment& assessment,
                                 double current_linear_mps, const SafetyOptions& options);

// Signed distance from a point (base_link) to the footprint rectangle (robot_front_m,
// robot_rear_m, robot_half_width_m): negative inside.
double FootprintDistance(Point2 p_base, const SafetyOptions& options);

// Whether following `command` for sweep_horizon_s from the current pose brings the footprint
// closer than sweep_margin_m to one of `points_base` (base_link) while getting closer to it:
// a robot already near a wall may always move away from it.
bool SweepCollides(const VelocityCommand& command, const std::vector<Point2>& points_base,
                   const SafetyOptions& options);
// The same check; returns the first point hit (base_link), nullopt when the sweep is clear.
std::optional<Point2> SweepHit(const VelocityCommand& command,
                               const std::vector<Point2>& points_base,
                               const SafetyOptions& options);

// Recent echo points in the odometry frame (see the echo memory above), one per 2 cm cell (the
// newest). Deterministic: iteration follows the cells' order.
class EchoMemory {
 public:
  explicit EchoMemory(const SafetyOptions& options) : options_(options) {}

  // Forgets the points older than echo_memory_s before `time_s` and those a cone of `scan` looks
  // through (more than 5 cm short of its echo), then adds the scan's echo points (beam centre
  // and cone edges) within echo_memory_range_m of the axle.
  void Add(const robot::SonarScan& scan, const std::vector<robot::SonarTransducer>& layout,
           const Pose2& T_odom_base, double time_s);
  // The remembered points (base_link of `T_odom_base`) within sweep_range_m of the axle and
  // not older than echo_memory_s at `time_s`, appended to `out`.
  void AppendNear(const Pose2& T_odom_base, double time_s, std::vector<Point2>& out) const;
  void Clear() { points_.clear(); }
  std::size_t size() const { return points_.size(); }

 private:
  struct Echo {
    Point2 p_odom;
    double time_s = 0.0;
  };
  SafetyOptions options_;
  std::map<std::pair<std::int64_t, std::int64_t>, Echo> points_;
};

}  // namespace floornav::nav
