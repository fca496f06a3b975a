#include "floornav/nav/pose_corrector.h"

#include <chrono>
#include <cmath>

#include "floornav/nav/navigator.h"

namespace floornav::nav {

namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

Expected<void> Validate(const GyroFusionOptions& o) {
  if (!(o.wheel_weight >= 0 && o.wheel_weight <= 1))
    return MakeError(ErrorCode::kConfig, "wheel_weight must be within [0, 1]");
  if (!(o.bias_time_constant_s > 0) || !std::isfinite(o.bias_time_constant_s))
    return MakeError(ErrorCode::kConfig, "bias_time_constant_s must be positive");
  if (!(o.still_linear_mps >= 0) || !(o.still_angular_radps >= 0))
    return MakeError(ErrorCode::kConfig, "still_linear_mps and still_angular_radps must be >= 0");
  return {};
}

robot::Odometry GyroFusion::Fuse(const robot::Odometry& wheels) {
  if (!IsFinite(wheels.T_odom_base)) return wheels;
  const bool gyro = options_.enabled && wheels.gyro_yaw_rad && std::isfinite(*wheels.gyro_yaw_rad);
  // Until a gyro reading is used the wheels' odometry passes bit for bit.
  if (!have_prev_ || (!gyro && !fusing_)) {
    fused_ = wheels.T_odom_base;
    prev_ = wheels;
    have_prev_ = true;
    return wheels;
  }
  const Pose2 step = Inverse(prev_.T_odom_base) * wheels.T_odom_base;  // the wheels', base frame
  double dyaw = step.yaw_rad;
  double rate = wheels.angular_radps;
  if (gyro && prev_.gyro_yaw_rad) {
    const double dt = std::max(0.0, ToSeconds(wheels.stamp - prev_.stamp));
    const double dg = *wheels.gyro_yaw_rad - *prev_.gyro_yaw_rad;
    const bool still = std::abs(wheels.linear_mps) <= options_.still_linear_mps &&
                       std::abs(wheels.angular_radps) <= options_.still_angular_radps &&
                       step.translation() == Point2{} && step.yaw_rad == 0.0;
    if (still && dt > 0) {
      // The mean of the still readings until bias_time_constant_s of them, then a running one.
      still_s_ += dt;
      bias_ +=
          (dg / dt - bias_) * std::min(1.0, dt / std::min(options_.bias_time_constant_s, still_s_));
    } else if (dt > 0) {
      const double w = options_.wheel_weight;
      dyaw = (1 - w) * (dg - bias_ * dt) + w * step.yaw_rad;
      fusing_ = true;
      rate = (1 - w) * (dg / dt - bias_) + w * wheels.angular_radps;
    }
  }
  fused_ = fused_ * Pose2{step.x, step.y, dyaw};
  fused_.yaw_rad = NormalizeAngle(fused_.yaw_rad);
  prev_ = wheels;
  robot::Odometry out = wheels;
  out.T_odom_base = fused_;
  out.angular_radps = rate;
  return out;
}

void PoseFrames::MoveBase(const Pose2& T_map_base_new) {
  const Pose2 T_map_odom_new = T_map_base_new * Inverse(T_odom_base);
  T_local_odom = T_local_odom * Inverse(T_map_odom) * T_map_odom_new;
  T_map_odom = T_map_odom_new;
  T_map_base = T_map_base_new;
}

PoseCorrector::PoseCorrector(const camera::FloorCamera& camera, const TrackingOptions& tracking,
                             const WallHeadingOptions& wall_heading,
                             const FloorOdometryOptions& floor_odometry,
                             const GyroFusionOptions& gyro)
    : tracking_options_(tracking),
      wall_options_(wall_heading),
      floor_options_(floor_odometry),
      tracker_(camera, tracking),
      wall_heading_(wall_heading),
      floor_odometry_(camera, floor_odometry),
      gyro_(gyro) {}

// Applied as a correction on the right of the current pose, so that a relocalization or
// SetPose between the frames stays as it is.
void PoseCorrector::MeasureFloorMotion(const cv::Mat& image, const cv::Mat& mask,
                                       bool facing_obstacle, bool localized, PoseFrames& pose,
                                       NavigatorTimings& timings) {
  if (!floor_options_.enabled) return;
  const auto t0 = std::chrono::steady_clock::now();
  const Pose2 odometry_prev_cur = Inverse(floor_prev_odom_) * pose.T_odom_base;
  floor_prev_odom_ = pose.T_odom_base;
  FloorMotion m = floor_odometry_.Observe(image, mask, odometry_prev_cur);
  if (facing_obstacle) {
    m.T_prev_cur.x = odometry_prev_cur.x;
    m.T_prev_cur.y = odometry_prev_cur.y;
  }
  last_floor_motion_ = m;
  timings.floor_odometry_ms = MsSince(t0);
  if (!m.accepted) return;
  ++timings.floor_odometry_accepted;
  const Pose2 fix = Inverse(odometry_prev_cur) * m.T_prev_cur;
  if (localized) {
    pose.MoveBase(pose.T_map_base * fix);
  } else {
    pose.T_local_odom = pose.T_local_odom * pose.T_odom_base * fix * Inverse(pose.T_odom_base);
  }
}

CorrectionGate PoseCorrector::Gate(const CorrectionInputs& in) const {
  const TrackingOptions& o = tracking_options_;
  CorrectionGate gate;
  const bool track_local = !in.localized && in.reference && o.local_map;
  // The turn-rate gate applies while mapping without a reference map only: in a fast turn
  // the view sweeps onto walls mapped moments ago or not at all, whereas the walls of a
  // reference map are known, and matching them in turns is what recovers a heading error.
  // A frame whose motion the floor odometry measured is matched (the tight heading prior
  // holds it).
  const bool turning_fast = !in.reference && !last_floor_motion_.accepted &&
                            o.max_turn_rate_radps > 0 &&
                            std::abs(in.odom_angular_radps) > o.max_turn_rate_radps;
  // An obstacle at the bumper, or one the robot waits for (most often a person, in no map,
  // filling the view): no match, its feet would pull it. Turning in place in front of an
  // obstacle closer than tracking.min_front_clearance_m (off by default): no match either.
  // Driving on, the match stays: passing a jamb is where it keeps the robot off the walls.
  const bool at_bumper = in.blocked || in.front_near_stop;
  const bool turning_in_place = std::abs(in.odom_linear_mps) < 0.05;
  const bool turning_near = o.min_front_clearance_m > 0 && turning_in_place && in.front_near_turn;
  if (!o.enabled)
    gate.no_track_reason = "tracking disabled";
  else if (!(in.localized || track_local))
    gate.no_track_reason = "not localized and no local map to track";
  else if (turning_fast)
    gate.no_track_reason = "turning fast";
  else if (at_bumper)
    gate.no_track_reason = "obstacle at the bumper";
  else if (turning_near)
    gate.no_track_reason = "turning close to an obstacle";
  gate.track = gate.no_track_reason == nullptr;
  gate.walls =
      wall_options_.enabled && in.localized && (!in.reference || wall_options_.with_reference_map);
  return gate;
}

void PoseCorrector::CorrectFrame(const cv::Mat& mask, const mapping::FrameIntegrator& integrator,
                                 const CorrectionInputs& in, PoseFrames& pose,
                                 NavigatorTimings& timings) {
  const CorrectionGate gate = Gate(in);
  if (!gate.track && !gate.walls) return;
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Point2> points = tracker_.FootPoints(mask, integrator);
  if (gate.track && in.localized) {
    TrackMap(points, in, pose, timings);
  } else if (gate.track) {
    TrackLocal(points, in, pose, timings);
  }
  if (gate.walls) CorrectHeading(points, pose, timings);
  timings.track_ms = MsSince(t0);
}

void PoseCorrector::TrackMap(const std::vector<Point2>& points, const CorrectionInputs& in,
                             PoseFrames& pose, NavigatorTimings& timings) {
  const bool recover = in.reference || tracking_options_.recover_without_reference;
  const TrackResult r = tracker_.Match(points, pose.T_map_base, *in.live, in.reference,
                                       last_floor_motion_.accepted, recover);
  last_track_ = r;
  ++timings.track_matches;
  if (r.accepted) {
    ++timings.track_accepted;
    large_corrections_ = 0;
    pose.MoveBase(r.T_map_base);
  } else if (recover && AgreeingLargeCorrection(r)) {
    ++timings.track_accepted;
    pose.MoveBase(r.proposed);
  }
}

void PoseCorrector::TrackLocal(const std::vector<Point2>& points, const CorrectionInputs& in,
                               PoseFrames& pose, NavigatorTimings& timings) {
  const TrackResult r =
      tracker_.Match(points, pose.T_local_odom * pose.T_odom_base, *in.local, nullptr,
                     last_floor_motion_.accepted, tracking_options_.recover_without_reference);
  last_track_ = r;
  ++timings.track_matches;
  if (r.accepted) {
    ++timings.track_accepted;
    pose.T_local_odom = r.T_map_base * Inverse(pose.T_odom_base);
  }
}

void PoseCorrector::CorrectHeading(const std::vector<Point2>& points, PoseFrames& pose,
                                   NavigatorTimings& timings) {
  const WallHeadingResult w = wall_heading_.Observe(points, pose.T_map_base);
  last_wall_heading_ = w;
  if (w.correction_rad == 0.0) return;
  ++timings.wall_heading_corrections;
  Pose2 corrected = pose.T_map_base;
  corrected.yaw_rad = NormalizeAngle(corrected.yaw_rad + w.correction_rad);
  pose.MoveBase(corrected);
}

// A correction refused as too large, proposed by tracking.large_correction_frames frames in a
// row that agree with each other: true (and the count restarts). Any other outcome restarts
// the count.
bool PoseCorrector::AgreeingLargeCorrection(const TrackResult& r) {
  const TrackingOptions& o = tracking_options_;
  if (o.large_correction_frames <= 0 || std::string_view(r.reason) != kCorrectionTooLarge) {
    large_corrections_ = 0;
    return false;
  }
  // The correction in base_link (r.T_map_base is the prediction when refused).
  const Pose2 correction = Inverse(r.T_map_base) * r.proposed;
  const bool agrees =
      large_corrections_ > 0 &&
      Distance(correction.translation(), last_large_correction_.translation()) <= o.large_agree_m &&
      std::abs(AngleDifference(correction.yaw_rad, last_large_correction_.yaw_rad)) <=
          o.large_agree_yaw_rad;
  large_corrections_ = agrees ? large_corrections_ + 1 : 1;
  last_large_correction_ = correction;
  if (large_corrections_ < o.large_correction_frames) return false;
  large_corrections_ = 0;
  return true;
}

}  // namespace floornav::nav
