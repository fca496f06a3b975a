// The simulated robot: a differential-drive base (Pioneer P3-DX-like by default) in a World,
// stepped by a simulated clock at a fixed step, with an odometry error model, a sonar ring,
// walking people, collision detection and the renderer as its camera.
//
// It implements robot::RobotBase and robot::CameraSource, so the navigator runs on it as on a
// real robot; the ground truth (true pose, collisions, labels) is available beside it.
// Nothing advances by itself: the caller calls Step() (typically once per control cycle).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include "floornav/core/clock.h"
#include "floornav/core/config.h"
#include "floornav/core/geometry.h"
#include "floornav/robot/robot_base.h"
#include "floornav/sim/camera_model.h"
#include "floornav/sim/renderer.h"
#include "floornav/sim/world.h"

namespace floornav::sim {

struct DiffDriveOptions {
  double wheel_base_m = 0.33;  // distance between the wheel contact points
  double wheel_radius_m = 0.0975;
  double max_linear_mps = 0.75;
  double max_angular_radps = 1.75;
  double max_linear_accel_mps2 = 0.6;
  double max_angular_accel_radps2 = 2.5;
  // Rectangular footprint in base_link (base_link = centre of the wheel axle). In floornav's
  // configuration the wheels, footprint and body height come from the robot model (app/config.h).
  double footprint_front_m = 0.21;
  double footprint_rear_m = 0.26;
  double footprint_half_width_m = 0.19;
  // Objects whose bottom is below this height touch the robot (the camera mast included):
  // a table top at 0.7 m is hit, a shelf board at 1 m is not.
  double body_height_m = 0.65;
};
Expected<void> Validate(const DiffDriveOptions& o);

// Odometry = what the encoders say. Each step's true wheel travels are scaled by the
// systematic errors, then noise with variance proportional to the distance (and rotation)
// travelled is added: a distance of d metres gets noise sd = distance_noise * sqrt(d); a
// rotation of a radians gets sd = heading_noise * sqrt(a) (+ heading_noise_per_m * sqrt(d)).
struct OdometryErrorOptions {
  double left_wheel_scale_error = 0.0;  // odometry left wheel travel = true * (1 + this)
  double right_wheel_scale_error = 0.0;
  double wheel_base_scale_error = 0.0;  // odometry assumes wheel base * (1 + this)
  double distance_noise_m_per_sqrt_m = 0.0;
  double heading_noise_rad_per_sqrt_rad = 0.0;
  double heading_noise_rad_per_sqrt_m = 0.0;
};
Expected<void> Validate(const OdometryErrorOptions& o);

// A realistic error model (about 1 cm per metre and a degree per turn): the default of
// SimulatorOptions. Tests that need exact odometry set `odometry = {}`.
OdometryErrorOptions TypicalOdometryError();

// A yaw-rate gyro (off by default). Over a step of dt in which the robot truly turns dth, the
// gyro's integrated heading grows by (1 + scale_error) * dth + bias * dt + noise with sd
// noise_density * sqrt(dt); the bias starts at a draw of sd turn_on_bias_sd_radps and walks
// with sd bias_walk * sqrt(dt). The defaults are those of a cheap MEMS yaw-rate gyro
// (docs/mission.md): 0.5 % scale error, 0.5 deg/s turn-on bias, 0.002 deg/s/sqrt(s) bias walk,
// 0.03 deg/s/sqrt(Hz) noise. Its draws come from their own generator (seed + 1): turning it on
// changes no other noise.
struct GyroOptions {
  bool enabled = false;
  double scale_error = 0.005;
  double turn_on_bias_sd_radps = 0.0087;
  double bias_walk_radps_per_sqrt_s = 3.5e-5;
  double noise_density_radps_per_sqrt_hz = 5.2e-4;
};
Expected<void> Validate(const GyroOptions& o);

struct SonarOptions {
  // Transducer mount poses in base_link. Empty: the 16-sonar ring of a Pioneer P3-DX. In
  // floornav's configuration the poses, beam and ranges come from robot.sonar (app/config.h).
  std::vector<Pose2> poses;
  double beam_width_rad = 0.26;  // full cone angle
  double min_range_m = 0.1;
  double max_range_m = 5.0;
  double noise_sigma_m = 0.01;  // Gaussian range noise
  // Objects whose bottom is above this height are not seen (a table top), their legs are.
  double max_object_base_m = 0.3;
};
Expected<void> Validate(const SonarOptions& o);

// The P3-DX sonar layout (ARIA's p3dx parameters), base_link = axle centre.
std::vector<Pose2> PioneerP3dxSonarPoses();

struct SimulatorOptions {
  DiffDriveOptions drive;
  OdometryErrorOptions odometry = TypicalOdometryError();
  SonarOptions sonar;
  GyroOptions gyro;
  SimCameraOptions camera;
  double step_s = 0.01;               // physics step; Step(dt) runs ceil(dt / step_s) of them
  std::uint64_t seed = 1;             // odometry and sonar noise (camera noise: camera.seed)
  bool people_wait_for_robot = true;  // a person stops rather than walk into the robot
  // A person kept waiting this long turns round and walks its loop the other way, as people
  // do when a robot stands in their way (0: waits for ever).
  double person_patience_s = 5.0;
  std::optional<Pose2> start;  // overrides world.start
};
Expected<void> Validate(const SimulatorOptions& o);

template <class V>
void VisitFields(DiffDriveOptions& o, V& v) {
  v("wheel_base_m", o.wheel_base_m);
  v("wheel_radius_m", o.wheel_radius_m);
  v("max_linear_mps", o.max_linear_mps);
  v("max_angular_radps", o.max_angular_radps);
  v("max_linear_accel_mps2", o.max_linear_accel_mps2);
  v("max_angular_accel_radps2", o.max_angular_accel_radps2);
  v("footprint_front_m", o.footprint_front_m);
  v("footprint_rear_m", o.footprint_rear_m);
  v("footprint_half_width_m", o.footprint_half_width_m);
  v("body_height_m", o.body_height_m);
}
template <class V>
void VisitFields(OdometryErrorOptions& o, V& v) {
  v("left_wheel_scale_error", o.left_wheel_scale_error);
  v("right_wheel_scale_error", o.right_wheel_scale_error);
  v("wheel_base_scale_error", o.wheel_base_scale_error);
  v("distance_noise_m_per_sqrt_m", o.distance_noise_m_per_sqrt_m);
  v("heading_noise_rad_per_sqrt_rad", o.heading_noise_rad_per_sqrt_rad);
  v("heading_noise_rad_per_sqrt_m", o.heading_noise_rad_per_sqrt_m);
}
template <class V>
void VisitFields(GyroOptions& o, V& v) {
  v("enabled", o.enabled);
  v("scale_error", o.scale_error);
  v("turn_on_bias_sd_radps", o.turn_on_bias_sd_radps);
  v("bias_walk_radps_per_sqrt_s", o.bias_walk_radps_per_sqrt_s);
  v("noise_density_radps_per_sqrt_hz", o.noise_density_radps_per_sqrt_hz);
}
template <class V>
void VisitFields(SonarOptions& o, V& v) {
  v("poses", o.poses);
  v("beam_width_rad", o.beam_width_rad);
  v("min_range_m", o.min_range_m);
  v("max_range_m", o.max_range_m);
  v("noise_sigma_m", o.noise_sigma_m);
  v("max_object_base_m", o.max_object_base_m);
}
template <class V>
void VisitFields(SimulatorOptions& o, V& v) {
  v("drive", o.drive);
  v("odometry", o.odometry);
  v("sonar", o.sonar);
  v("gyro", o.gyro);
  v("camera", o.camera);
  v("step_s", o.step_s);
  v("seed", o.seed);
  v("people_wait_for_robot", o.people_wait_for_robot);
  v("person_patience_s", o.person_patience_s);
  v("start", o.start);
}

class Simulator : public robot::RobotBase, public robot::CameraSource {
 public:
  // Checks the options (FLOORNAV_CHECK: validate user input with Validate() first).
  Simulator(World world, SimulatorOptions options);
  ~Simulator() override;

  // Advances people, the robot's velocity (acceleration limits) and pose, odometry and the
  // clock by dt in fixed steps. A step that would make the footprint touch a wall, object or
  // person is not taken: the robot stops (velocity and command zeroed) and, if it was not
  // already in contact, CollisionCount() grows by one.
  void Step(Duration dt);

  // Ground truth.
  Pose2 TruePose() const { return true_pose_; }
  int CollisionCount() const { return collision_count_; }
  bool InContact() const { return in_contact_; }
  double TimeS() const { return time_s_; }
  Timestamp Now() const { return FromSeconds(time_s_); }
  double TrueLinearMps() const { return v_; }
  double TrueAngularRadps() const { return w_; }
  double DistanceTravelledM() const { return distance_m_; }
  std::vector<Point2> PersonPositions() const { return person_pos_; }
  const World& world() const { return world_; }
  const SimulatorOptions& options() const { return options_; }
  // The camera renderer (built on first use: building it takes a few tens of ms).
  const Renderer& renderer() const;
  // The exact floor camera of the simulated camera (floor frame = base_link).
  camera::FloorCamera TrueCamera() const;
  // The last frame Capture() rendered (labels, depth: ground truth); empty before the first.
  const RenderOutput& LastRender() const { return last_render_; }
  // "Kidnapping": moves the robot without telling odometry (odometry is NOT reset).
  void Teleport(const Pose2& T_world_base);
  // True when the footprint at this pose touches a static obstacle or a person.
  bool FootprintCollides(const Pose2& T_world_base) const;

  // RobotBase.
  Expected<void> SetVelocity(double linear_mps, double angular_radps) override;
  Expected<void> Stop() override;
  Expected<robot::Odometry> ReadOdometry() override;
  Expected<robot::SonarScan> ReadSonar() override;
  const std::vector<robot::SonarTransducer>& SonarLayout() const override { return sonars_; }
  // CameraSource: renders at the true pose and time (stamp = Now()).
  Expected<robot::Frame> Capture() override;

  // Noise-free sonar ranges at a pose (for tests and the sonar model's ground truth).
  std::vector<double> TrueSonarRanges(const Pose2& T_world_base) const;

 private:
  void StepOnce(double dt);
  void StepPeople(double dt);
  void StepGyro(double dt, double true_turn_rad);

  World world_;
  SimulatorOptions options_;
  mutable std::unique_ptr<Renderer> renderer_;
  struct Geometry;  // the collision and sonar index of the static scene
  std::unique_ptr<Geometry> geometry_;
  std::vector<robot::SonarTransducer> sonars_;
  std::mt19937_64 rng_;
  std::mt19937_64 gyro_rng_;  // the gyro's draws only
  double gyro_yaw_ = 0.0;     // the gyro's integrated heading
  double gyro_bias_ = 0.0;    // rad/s
  double gyro_rate_ = 0.0;    // the last step's reading, rad/s

  double time_s_ = 0.0;
  Pose2 true_pose_;
  Pose2 odom_pose_;
  double v_ = 0.0, w_ = 0.0;          // true current velocities
  double cmd_v_ = 0.0, cmd_w_ = 0.0;  // commanded
  double odom_v_ = 0.0, odom_w_ = 0.0;
  double distance_m_ = 0.0;
  int collision_count_ = 0;
  bool in_contact_ = false;
  std::vector<double> person_s_;          // arc length along each person's loop
  std::vector<double> person_direction_;  // +1 along the loop, -1 the other way round
  std::vector<double> person_waited_s_;   // how long each person has waited for the robot
  std::vector<Point2> person_pos_;
  RenderOutput last_render_;
};

// A simple waypoint follower for the recorder and demos: turn in place towards the next
// waypoint when the heading error is large, else drive and steer. Uses the TRUE pose.
struct WaypointDriveOptions {
  double linear_mps = 0.4;
  double angular_gain = 2.0;
  double turn_in_place_rad = 0.5;
  double reached_m = 0.05;
  double control_period_s = 0.1;
  double timeout_s = 600.0;
};
// Drives the simulator through the waypoints (world frame), calling `on_tick` after every
// control period (return false to abort). Fails with kTimeout, or kStartBlocked when the robot
// is stuck after a collision.
Expected<void> DriveWaypoints(Simulator& sim, const std::vector<Point2>& waypoints,
                              const WaypointDriveOptions& options,
                              const std::function<bool(Simulator&)>& on_tick);

}  // namespace floornav::sim
