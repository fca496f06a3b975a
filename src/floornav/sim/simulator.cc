#include "floornav/sim/simulator.h"

#include <algorithm>
#include <cmath>

#include "floornav/core/check.h"
#include "floornav/sim/internal/scene.h"

namespace floornav::sim {

Expected<void> Validate(const DiffDriveOptions& o) {
  if (!(o.wheel_base_m > 0) || !(o.wheel_radius_m > 0))
    return MakeError(ErrorCode::kConfig, "wheel_base_m and wheel_radius_m must be > 0");
  if (!(o.max_linear_mps > 0) || !(o.max_angular_radps > 0))
    return MakeError(ErrorCode::kConfig, "max speeds must be > 0");
  if (!(o.max_linear_accel_mps2 > 0) || !(o.max_angular_accel_radps2 > 0))
    return MakeError(ErrorCode::kConfig, "max accelerations must be > 0");
  if (!(o.footprint_front_m + o.footprint_rear_m > 0) || !(o.footprint_half_width_m > 0))
    return MakeError(ErrorCode::kConfig, "the footprint must have a positive area");
  if (!(o.body_height_m > 0)) return MakeError(ErrorCode::kConfig, "body_height_m must be > 0");
  return {};
}

Expected<void> Validate(const OdometryErrorOptions& o) {
  for (double v : {o.left_wheel_scale_error, o.right_wheel_scale_error, o.wheel_base_scale_error}) {
    if (std::abs(v) >= 0.5)
      return MakeError(ErrorCode::kConfig, "scale errors must be in (-0.5, 0.5)");
  }
  if (o.distance_noise_m_per_sqrt_m < 0 || o.heading_noise_rad_per_sqrt_rad < 0 ||
      o.heading_noise_rad_per_sqrt_m < 0)
    return MakeError(ErrorCode::kConfig, "noise levels must be >= 0");
  return {};
}

Expected<void> Validate(const SonarOptions& o) {
  if (!(o.beam_width_rad > 0 && o.beam_width_rad < kPi))
    return MakeError(ErrorCode::kConfig, "beam_width_rad must be in (0, pi)");
  if (!(o.min_range_m >= 0 && o.max_range_m > o.min_range_m))
    return MakeError(ErrorCode::kConfig, "need 0 <= min_range_m < max_range_m");
  if (o.noise_sigma_m < 0) return MakeError(ErrorCode::kConfig, "noise_sigma_m must be >= 0");
  return {};
}

Expected<void> Validate(const SimulatorOptions& o) {
  if (!(o.step_s > 0 && o.step_s <= 0.1))
    return MakeError(ErrorCode::kConfig, "step_s must be in (0, 0.1]");
  if (!(o.person_patience_s >= 0) || !std::isfinite(o.person_patience_s))
    return MakeError(ErrorCode::kConfig, "person_patience_s must be >= 0");
  if (auto ok = Validate(o.drive); !ok) return tl::unexpected(Annotate(ok.error(), "drive"));
  if (auto ok = Validate(o.odometry); !ok) return tl::unexpected(Annotate(ok.error(), "odometry"));
  if (auto ok = Validate(o.sonar); !ok) return tl::unexpected(Annotate(ok.error(), "sonar"));
  if (auto ok = Validate(o.gyro); !ok) return tl::unexpected(Annotate(ok.error(), "gyro"));
  if (auto ok = Validate(o.camera); !ok) return tl::unexpected(Annotate(ok.error(), "camera"));
  return {};
}

Expected<void> Validate(const GyroOptions& o) {
  for (const double v :
       {o.turn_on_bias_sd_radps, o.bias_walk_radps_per_sqrt_s, o.noise_density_radps_per_sqrt_hz})
    if (!(v >= 0) || !std::isfinite(v))
      return MakeError(ErrorCode::kConfig, "the bias and noise figures must be >= 0 and finite");
  if (!(std::abs(o.scale_error) < 0.5))
    return MakeError(ErrorCode::kConfig, "scale_error must be within (-0.5, 0.5)");
  return {};
}

OdometryErrorOptions TypicalOdometryError() {
  OdometryErrorOptions o;
  o.left_wheel_scale_error = 0.003;
  o.right_wheel_scale_error = -0.002;
  o.wheel_base_scale_error = 0.01;
  o.distance_noise_m_per_sqrt_m = 0.01;
  o.heading_noise_rad_per_sqrt_rad = 0.02;
  o.heading_noise_rad_per_sqrt_m = 0.005;
  return o;
}

std::vector<Pose2> PioneerP3dxSonarPoses() {
  // ARIA p3dx.p: x, y in mm, heading in degrees, relative to the robot centre.
  static const double kTable[16][3] = {
      {69, 136, 90},     {114, 119, 50},     {148, 78, 30},     {166, 27, 10},
      {166, -27, -10},   {148, -78, -30},    {114, -119, -50},  {69, -136, -90},
      {-157, -136, -90}, {-203, -119, -130}, {-237, -78, -150}, {-255, -27, -170},
      {-255, 27, 170},   {-237, 78, 150},    {-203, 119, 130},  {-157, 136, 90}};
  std::vector<Pose2> out;
  for (const auto& r : kTable) out.push_back({r[0] / 1000.0, r[1] / 1000.0, DegToRad(r[2])});
  return out;
}

namespace {

Point2 Dir(double a) { return {std::cos(a), std::sin(a)}; }

// Clips segment a-b (parameter s in [0, 1]) to the half-plane cross(e, p - o) * sign >= 0.
bool ClipHalfPlane(Point2 o, Point2 e, double sign, Point2 a, Point2 b, double* s0, double* s1) {
  const double fa = sign * Cross(e, a - o), fb = sign * Cross(e, b - o);
  if (fa < 0 && fb < 0) return false;
  if (fa >= 0 && fb >= 0) return true;
  const double s = fa / (fa - fb);
  if (fa < 0) {
    *s0 = std::max(*s0, s);
  } else {
    *s1 = std::min(*s1, s);
  }
  return *s0 <= *s1;
}

// Smallest distance from o to the part of segment a-b inside the wedge of half-angle `half`
// around `heading`; +inf when no part is inside.
double SegmentInWedge(Point2 o, double heading, double half, Point2 a, Point2 b) {
  double s0 = 0, s1 = 1;
  if (!ClipHalfPlane(o, Dir(heading - half), 1, a, b, &s0, &s1)) return INFINITY;
  if (!ClipHalfPlane(o, Dir(heading + half), -1, a, b, &s0, &s1)) return INFINITY;
  const Point2 e = b - a;
  const double len2 = SquaredNorm(e);
  double s = len2 > 0 ? Dot(o - a, e) / len2 : 0;
  s = std::clamp(s, s0, s1);
  return Distance(o, a + s * e);
}

double CircleInWedge(Point2 o, double heading, double half, Point2 c, double r) {
  const Point2 oc = c - o;
  const double d = Norm(oc);
  if (d <= r) return 0;
  if (std::abs(AngleDifference(std::atan2(oc.y, oc.x), heading)) <= half) return d - r;
  double best = INFINITY;
  for (double a : {heading - half, heading + half}) {
    const Point2 e = Dir(a);
    const double along = Dot(oc, e);
    const double perp2 = SquaredNorm(oc) - along * along;
    if (along > 0 && perp2 <= r * r) best = std::min(best, along - std::sqrt(r * r - perp2));
  }
  return best;
}

// Exact motion along a circular arc of length ds turning by dth.
Pose2 ArcStep(const Pose2& p, double ds, double dth) {
  Pose2 next = p;
  if (std::abs(dth) < 1e-12) {
    next.x += ds * std::cos(p.yaw_rad + dth / 2);
    next.y += ds * std::sin(p.yaw_rad + dth / 2);
  } else {
    const double r = ds / dth;
    next.x += r * (std::sin(p.yaw_rad + dth) - std::sin(p.yaw_rad));
    next.y -= r * (std::cos(p.yaw_rad + dth) - std::cos(p.yaw_rad));
  }
  next.yaw_rad = NormalizeAngle(p.yaw_rad + dth);
  return next;
}

bool PointInConvex(const internal::Prism& p, Point2 q) {
  for (std::size_t i = 0; i < p.normals.size(); ++i) {
    if (Dot(p.normals[i], q) > p.offsets[i]) return false;
  }
  return true;
}

}  // namespace

struct Simulator::Geometry {
  internal::Scene scene;
  internal::GridIndex index;
};

Simulator::Simulator(World world, SimulatorOptions options)
    : world_(std::move(world)),
      options_(std::move(options)),
      rng_(options_.seed),
      gyro_rng_(options_.seed + 1) {
  FLOORNAV_CHECK_MSG(Validate(options_).has_value(), "invalid SimulatorOptions");
  FillDefaultBounds(world_);
  if (options_.sonar.poses.empty()) options_.sonar.poses = PioneerP3dxSonarPoses();
  for (const auto& p : options_.sonar.poses) sonars_.push_back({p});
  geometry_ = std::make_unique<Geometry>();
  geometry_->scene = internal::BuildScene(world_);
  geometry_->index = internal::GridIndex(geometry_->scene, 0.5);
  true_pose_ = options_.start ? *options_.start : world_.start;
  if (options_.gyro.enabled)
    gyro_bias_ =
        options_.gyro.turn_on_bias_sd_radps * std::normal_distribution<double>(0.0, 1.0)(gyro_rng_);
  for (const auto& p : world_.people) {
    person_s_.push_back(0.0);
    person_direction_.push_back(1.0);
    person_waited_s_.push_back(0.0);
    person_pos_.push_back(PersonPositionAt(p, 0.0));
  }
}

Simulator::~Simulator() = default;

const Renderer& Simulator::renderer() const {
  if (!renderer_) renderer_ = std::make_unique<Renderer>(world_, options_.camera);
  return *renderer_;
}

camera::FloorCamera Simulator::TrueCamera() const { return TrueFloorCamera(options_.camera); }

namespace {
std::vector<Point2> Footprint(const DiffDriveOptions& d, const Pose2& T) {
  return {T * Point2{d.footprint_front_m, -d.footprint_half_width_m},
          T * Point2{d.footprint_front_m, d.footprint_half_width_m},
          T * Point2{-d.footprint_rear_m, d.footprint_half_width_m},
          T * Point2{-d.footprint_rear_m, -d.footprint_half_width_m}};
}
}  // namespace

bool Simulator::FootprintCollides(const Pose2& T_world_base) const {
  const auto fp = Footprint(options_.drive, T_world_base);
  const double body = options_.drive.body_height_m;
  bool hit = false;
  const auto& scene = geometry_->scene;
  geometry_->index.ForEachInPolygon(fp, [&](std::int32_t id) {
    if (hit) return;
    if (id >= 0) {
      const auto& p = scene.prisms[id];
      if (p.zmin < body && internal::ConvexOverlap(p.poly, fp)) hit = true;
    } else {
      const auto& c = scene.circles[~id];
      if (c.zmin < body && internal::ConvexCircleOverlap(fp, c.c, c.r)) hit = true;
    }
  });
  if (hit) return true;
  for (std::size_t i = 0; i < person_pos_.size(); ++i) {
    if (internal::ConvexCircleOverlap(fp, person_pos_[i], world_.people[i].radius_m)) return true;
  }
  return false;
}

void Simulator::StepPeople(double dt) {
  const std::vector<Point2> robot = Footprint(options_.drive, true_pose_);
  for (std::size_t i = 0; i < world_.people.size(); ++i) {
    const Person& p = world_.people[i];
    const double s_next = person_s_[i] + person_direction_[i] * p.speed_mps * dt;
    const Point2 next =
        PersonPositionAt(p, s_next / std::max(1e-9, p.speed_mps) * (p.speed_mps > 0 ? 1.0 : 0.0));
    if (options_.people_wait_for_robot &&
        internal::ConvexCircleOverlap(robot, next, p.radius_m + 0.1)) {
      // Wait for the robot to pass; a robot that stays (it may itself be waiting for the
      // person) is walked away from.
      person_waited_s_[i] += dt;
      if (options_.person_patience_s > 0 && person_waited_s_[i] >= options_.person_patience_s) {
        person_direction_[i] = -person_direction_[i];
        person_waited_s_[i] = 0.0;
      }
      continue;
    }
    person_waited_s_[i] = 0.0;
    person_s_[i] = s_next;
    person_pos_[i] = next;
  }
}

void Simulator::StepOnce(double dt) {
  const auto& d = options_.drive;
  StepPeople(dt);
  // Acceleration limits.
  auto approach = [&](double cur, double target, double max_step) {
    return cur + std::clamp(target - cur, -max_step, max_step);
  };
  v_ = approach(v_, cmd_v_, d.max_linear_accel_mps2 * dt);
  w_ = approach(w_, cmd_w_, d.max_angular_accel_radps2 * dt);
  const double ds = v_ * dt, dth = w_ * dt;
  double turned = 0.0;  // the true heading change of this step
  if (ds != 0 || dth != 0) {
    const Pose2 next = ArcStep(true_pose_, ds, dth);
    if (FootprintCollides(next)) {
      if (!in_contact_) ++collision_count_;
      in_contact_ = true;
      v_ = w_ = cmd_v_ = cmd_w_ = 0;
      odom_v_ = odom_w_ = 0;
    } else {
      in_contact_ = false;
      true_pose_ = next;
      turned = dth;
      distance_m_ += std::abs(ds);
      // Odometry: the encoders' view of the same wheel travels.
      const auto& e = options_.odometry;
      const double b = d.wheel_base_m;
      const double dl = (ds - dth * b / 2) * (1 + e.left_wheel_scale_error);
      const double dr = (ds + dth * b / 2) * (1 + e.right_wheel_scale_error);
      double ods = (dl + dr) / 2;
      double odth = (dr - dl) / (b * (1 + e.wheel_base_scale_error));
      std::normal_distribution<double> n01(0.0, 1.0);
      if (e.distance_noise_m_per_sqrt_m > 0)
        ods += e.distance_noise_m_per_sqrt_m * std::sqrt(std::abs(ds)) * n01(rng_);
      const double var_th =
          e.heading_noise_rad_per_sqrt_rad * e.heading_noise_rad_per_sqrt_rad * std::abs(dth) +
          e.heading_noise_rad_per_sqrt_m * e.heading_noise_rad_per_sqrt_m * std::abs(ds);
      if (var_th > 0) odth += std::sqrt(var_th) * n01(rng_);
      odom_pose_ = ArcStep(odom_pose_, ods, odth);
      odom_v_ = ods / dt;
      odom_w_ = odth / dt;
    }
  } else {
    odom_v_ = odom_w_ = 0;
  }
  if (options_.gyro.enabled) StepGyro(dt, turned);
  time_s_ += dt;
}

void Simulator::StepGyro(double dt, double true_turn_rad) {
  const GyroOptions& g = options_.gyro;
  std::normal_distribution<double> n01(0.0, 1.0);
  gyro_bias_ += g.bias_walk_radps_per_sqrt_s * std::sqrt(dt) * n01(gyro_rng_);
  const double dyaw = (1 + g.scale_error) * true_turn_rad + gyro_bias_ * dt +
                      g.noise_density_radps_per_sqrt_hz * std::sqrt(dt) * n01(gyro_rng_);
  gyro_yaw_ += dyaw;
  gyro_rate_ = dyaw / dt;
}

void Simulator::Step(Duration dt) {
  const double total = ToSeconds(dt);
  if (!(total > 0)) return;
  const int n = std::max(1, static_cast<int>(std::ceil(total / options_.step_s - 1e-9)));
  const double h = total / n;
  for (int i = 0; i < n; ++i) StepOnce(h);
}

void Simulator::Teleport(const Pose2& T_world_base) {
  true_pose_ = T_world_base;
  v_ = w_ = 0;
  in_contact_ = false;
}

Expected<void> Simulator::SetVelocity(double linear_mps, double angular_radps) {
  if (!std::isfinite(linear_mps) || !std::isfinite(angular_radps))
    return MakeError(ErrorCode::kInvalidArgument, "velocity must be finite");
  cmd_v_ = std::clamp(linear_mps, -options_.drive.max_linear_mps, options_.drive.max_linear_mps);
  cmd_w_ = std::clamp(angular_radps, -options_.drive.max_angular_radps,
                      options_.drive.max_angular_radps);
  return {};
}

Expected<void> Simulator::Stop() {
  cmd_v_ = cmd_w_ = 0;
  return {};
}

Expected<robot::Odometry> Simulator::ReadOdometry() {
  robot::Odometry o;
  o.stamp = Now();
  o.T_odom_base = odom_pose_;
  o.linear_mps = odom_v_;
  o.angular_radps = odom_w_;
  if (options_.gyro.enabled) {
    o.gyro_yaw_rad = gyro_yaw_;
    o.gyro_yaw_rate_radps = gyro_rate_;
  }
  return o;
}

std::vector<double> Simulator::TrueSonarRanges(const Pose2& T_world_base) const {
  const auto& so = options_.sonar;
  const double half = so.beam_width_rad / 2;
  const auto& scene = geometry_->scene;
  std::vector<double> out;
  std::vector<std::uint8_t> seen_p(scene.prisms.size()), seen_c(scene.circles.size());
  for (const auto& t : sonars_) {
    const Pose2 T = T_world_base * t.T_base_sonar;
    const Point2 o = T.translation();
    const double R = so.max_range_m;
    const double Rt = R / std::cos(half / 2);
    const std::vector<Point2> wedge = {
        o, o + R * Dir(T.yaw_rad - half), o + Rt * Dir(T.yaw_rad - half / 2),
        o + Rt * Dir(T.yaw_rad + half / 2), o + R * Dir(T.yaw_rad + half)};
    std::fill(seen_p.begin(), seen_p.end(), 0);
    std::fill(seen_c.begin(), seen_c.end(), 0);
    double best = INFINITY;
    geometry_->index.ForEachInPolygon(wedge, [&](std::int32_t id) {
      if (id >= 0) {
        if (seen_p[id]) return;
        seen_p[id] = 1;
        const auto& p = scene.prisms[id];
        if (p.zmin > so.max_object_base_m) return;
        if (PointInConvex(p, o)) {
          best = 0;
          return;
        }
        for (std::size_t i = 0; i < p.poly.size(); ++i) {
          best = std::min(
              best, SegmentInWedge(o, T.yaw_rad, half, p.poly[i], p.poly[(i + 1) % p.poly.size()]));
        }
      } else {
        if (seen_c[~id]) return;
        seen_c[~id] = 1;
        const auto& c = scene.circles[~id];
        if (c.zmin > so.max_object_base_m) return;
        best = std::min(best, CircleInWedge(o, T.yaw_rad, half, c.c, c.r));
      }
    });
    for (std::size_t i = 0; i < person_pos_.size(); ++i) {
      best = std::min(best,
                      CircleInWedge(o, T.yaw_rad, half, person_pos_[i], world_.people[i].radius_m));
    }
    out.push_back(best);
  }
  return out;
}

Expected<robot::SonarScan> Simulator::ReadSonar() {
  const auto& so = options_.sonar;
  robot::SonarScan scan;
  scan.stamp = Now();
  scan.min_range_m = so.min_range_m;
  scan.max_range_m = so.max_range_m;
  scan.beam_width_rad = so.beam_width_rad;
  std::normal_distribution<double> n01(0.0, 1.0);
  for (double r : TrueSonarRanges(true_pose_)) {
    if (!(r <= so.max_range_m)) {
      scan.ranges_m.push_back(so.max_range_m);
      continue;
    }
    if (so.noise_sigma_m > 0) r += so.noise_sigma_m * n01(rng_);
    scan.ranges_m.push_back(std::clamp(r, so.min_range_m, so.max_range_m));
  }
  return scan;
}

Expected<robot::Frame> Simulator::Capture() {
  last_render_ = renderer().Render(true_pose_, time_s_, person_pos_);
  robot::Frame f;
  f.stamp = Now();
  f.bgr = last_render_.bgr;
  return f;
}

Expected<void> DriveWaypoints(Simulator& sim, const std::vector<Point2>& waypoints,
                              const WaypointDriveOptions& options,
                              const std::function<bool(Simulator&)>& on_tick) {
  const double t_end = sim.TimeS() + options.timeout_s;
  const Duration period = FromSeconds(options.control_period_s);
  for (const Point2& goal : waypoints) {
    double best_dist = INFINITY, best_time = sim.TimeS();
    while (true) {
      const Pose2 p = sim.TruePose();
      const double dist = Distance(p.translation(), goal);
      if (dist <= options.reached_m) break;
      if (sim.TimeS() > t_end)
        return MakeError(ErrorCode::kTimeout, "did not reach ({}, {}) within {} s", goal.x, goal.y,
                         options.timeout_s);
      if (dist < best_dist - 0.01) {
        best_dist = dist;
        best_time = sim.TimeS();
      } else if (sim.TimeS() - best_time > 15.0) {
        return MakeError(ErrorCode::kTimeout,
                         "stuck at ({:.2f}, {:.2f}) on the way to ({}, {}) ({} collisions)", p.x,
                         p.y, goal.x, goal.y, sim.CollisionCount());
      }
      const double bearing = std::atan2(goal.y - p.y, goal.x - p.x);
      const double err = AngleDifference(bearing, p.yaw_rad);
      double v = 0, w = options.angular_gain * err;
      if (std::abs(err) < options.turn_in_place_rad) {
        v = std::min(options.linear_mps, 1.2 * dist) * std::cos(err);
      }
      (void)sim.SetVelocity(v, w);
      sim.Step(period);
      if (on_tick && !on_tick(sim)) return {};
    }
  }
  (void)sim.Stop();
  return {};
}

}  // namespace floornav::sim
