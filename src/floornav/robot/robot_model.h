// The robot floornav drives, declared once: its body (footprint and bumpers), wheels, sonar ring
// and camera mount, plus the clearance the planner keeps around the body. The app loads it from
// the `robot:` section of its configuration and derives every module's copy of these facts from
// it (app/config.h), so the planner, the navigator, the sonar safety, the simulator, the web page
// and the map pictures all see the same robot.
//
// Frames: base_link is the centre of the wheel axle on the floor, x forward, y left (REP-103).
#pragma once

#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"

namespace floornav::robot {

// The body's outline on the floor: a rectangle in base_link whose front and rear edges are the
// bumpers. Defaults: a Pioneer P3-DX (0.47 m long, 0.38 m wide, the axle 0.21 m behind the
// front bumper).
struct Footprint {
  double front_m = 0.21;       // axle to the front bumper
  double rear_m = 0.26;        // axle to the rear bumper
  double half_width_m = 0.19;  // half the body width
};
Expected<void> Validate(const Footprint& f);

// The sonar ring: transducer mount poses and what every transducer measures.
struct SonarRing {
  std::vector<Pose2> poses;      // T_base_sonar; empty: the 16-sonar ring of a Pioneer P3-DX
  double beam_width_rad = 0.26;  // full cone angle
  double min_range_m = 0.1;
  double max_range_m = 5.0;
};
Expected<void> Validate(const SonarRing& s);

// Where the camera sits on base_link. Default: 0.6 m high, 0.15 m ahead of the axle, pitched
// 28 degrees down: the floor is visible from about 0.63 m to about 7 m ahead.
struct CameraMount {
  double x_m = 0.15;
  double y_m = 0.0;
  double height_m = 0.6;
  double pitch_rad = 0.4887;  // positive = looking down
  double yaw_rad = 0.0;       // positive = looking left
};
Expected<void> Validate(const CameraMount& m);

struct RobotModel {
  Footprint footprint;
  double wheel_base_m = 0.33;  // distance between the wheel contact points
  double wheel_radius_m = 0.0975;
  // Objects whose bottom is below this height touch the robot (the camera mast included): a
  // table top at 0.7 m is hit, a shelf board at 1 m is not.
  double body_height_m = 0.65;
  SonarRing sonar;
  CameraMount camera_mount;
  // The planner plans for a robot this much wider than the footprint (half on each side):
  // visibility-graph paths touch the grown obstacles' corners, and the navigator's own
  // nav.safety_margin_m comes on top.
  double planning_clearance_m = 0.12;
};
// Checks every field; the message names the field ("footprint.half_width_m must be > 0 ...").
Expected<void> Validate(const RobotModel& m);

// The body width, 2 * half_width_m.
double BodyWidthM(const Footprint& f);
// The width the planner grows obstacles for: the body width plus planning_clearance_m.
double PlanningWidthM(const RobotModel& m);
// The radius of the smallest disc about base_link holding the footprint (for pictures).
double BoundingRadiusM(const Footprint& f);
// The footprint's corners in base_link: front right, front left, rear left, rear right.
std::vector<Point2> FootprintCorners(const Footprint& f);

template <class V>
void VisitFields(Footprint& f, V& v) {
  v("front_m", f.front_m);
  v("rear_m", f.rear_m);
  v("half_width_m", f.half_width_m);
}
template <class V>
void VisitFields(SonarRing& s, V& v) {
  v("poses", s.poses);
  v("beam_width_rad", s.beam_width_rad);
  v("min_range_m", s.min_range_m);
  v("max_range_m", s.max_range_m);
}
template <class V>
void VisitFields(CameraMount& m, V& v) {
  v("x_m", m.x_m);
  v("y_m", m.y_m);
  v("height_m", m.height_m);
  v("pitch_rad", m.pitch_rad);
  v("yaw_rad", m.yaw_rad);
}
template <class V>
void VisitFields(RobotModel& m, V& v) {
  v("footprint", m.footprint);
  v("wheel_base_m", m.wheel_base_m);
  v("wheel_radius_m", m.wheel_radius_m);
  v("body_height_m", m.body_height_m);
  v("sonar", m.sonar);
  v("camera_mount", m.camera_mount);
  v("planning_clearance_m", m.planning_clearance_m);
}

}  // namespace floornav::robot
