// One control cycle of the navigator: odometry, sonar, frame (pose corrections, then the maps),
// the mode's command, and the safety governor's last word before the wheels.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "floornav/nav/internal/navigator_impl.h"

namespace floornav::nav {

namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

VelocityCommand Navigator::Impl::Update(const SensorInputs& in) {
  const auto t_start = std::chrono::steady_clock::now();
  now = in.now;
  const double dt = have_time ? std::clamp(ToSeconds(now - last_time), 0.0, 1.0) : 0.0;
  have_time = true;
  last_time = now;
  ++st.timings.cycles;

  if (!TakeOdometry(corrector.FuseGyro(in.odometry))) {
    SetStatus("odometry is not finite: stopped");
    st.command = {};
    return {};
  }
  RecordTrajectory();
  if (in.sonar) ProcessSonar(*in.sonar);
  governor.ExpireScan(now);
  if (in.frame) ProcessFrame(*in.frame);
  if (st.localized && live.ReleaseTransientObstacles(position(), now)) ++st.map_version;
  TrackStep();

  VelocityCommand cmd = Govern(ModeCommand(dt));
  if (!std::isfinite(cmd.linear_mps) || !std::isfinite(cmd.angular_radps)) cmd = {};
  st.command = cmd;
  st.timings.cycle_ms = MsSince(t_start);
  return cmd;
}

// The odometry of this cycle: distance and turn bookkeeping, the pose frames, a pending
// SetPose, the home position. False (nothing taken) when it is not finite.
bool Navigator::Impl::TakeOdometry(const robot::Odometry& odometry) {
  if (!IsFinite(odometry.T_odom_base)) return false;
  const Pose2 odom = odometry.T_odom_base;
  if (have_odom) {
    const double d = Distance(odom.translation(), last_odom_pose.translation());
    st.distance_driven_m += d;
    const double turn = std::abs(AngleDifference(odom.yaw_rad, last_odom_pose.yaw_rad));
    relocalizer.AddMotion(d, turn);
    recovery.AddTurn(turn);
  }
  const bool first_odometry = !have_odom;
  have_odom = true;
  last_odom_pose = odom;
  pose.T_odom_base = odom;
  odom_angular_radps = odometry.angular_radps;
  odom_linear_mps = odometry.linear_mps;
  if (pending_pose) {
    pose.T_map_odom = *pending_pose * Inverse(odom);
    pending_pose.reset();
  }
  pose.T_map_base = pose.T_map_odom * pose.T_odom_base;
  if (first_odometry && !home_set) st.home = position();
  return true;
}

void Navigator::Impl::ProcessSonar(const robot::SonarScan& scan) {
  governor.OnScan(scan, pose.T_odom_base, now);
  relocalizer.OnSonar(scan);
  if (st.localized && live.IntegrateSonar(pipeline, scan.ranges_m, pose.T_map_base))
    ++st.map_version;
}

void Navigator::Impl::ProcessFrame(const robot::Frame& frame) {
  if (frame.bgr.empty()) return;
  if (have_frame_time && options.frame_min_period_s > 0 &&
      ToSeconds(now - last_frame_time) < options.frame_min_period_s)
    return;
  const auto t0 = std::chrono::steady_clock::now();
  auto mask = pipeline.Segment(frame.bgr);
  st.timings.segment_ms = MsSince(t0);
  if (!mask) {
    SetStatus("frame skipped: " + mask.error().message);
    return;
  }
  have_frame_time = true;
  last_frame_time = now;
  last_mask = *mask;
  last_frame = frame.bgr;
  ++st.timings.frames;
  const bool facing = FacingObstacle();
  CorrectPose(facing);
  if (facing) {
    ++st.timings.frames_facing_obstacle;
    return;
  }
  IntegrateFrame();
}

// Floor odometry always; pose tracking and the wall heading only for a frame not facing an
// obstacle (they run before the frame is integrated, so it is integrated with the corrected
// pose).
void Navigator::Impl::CorrectPose(bool facing_obstacle) {
  corrector.MeasureFloorMotion(last_frame, last_mask, facing_obstacle, st.localized, pose,
                               st.timings);
  if (facing_obstacle) return;
  CorrectionInputs in;
  in.localized = st.localized;
  in.live = &live.votes();
  in.local = &relocalizer.local();
  in.reference = reference();
  in.odom_linear_mps = odom_linear_mps;
  in.odom_angular_radps = odom_angular_radps;
  in.blocked = governor.blocked();
  in.front_near_stop = governor.FrontCloserThan(options.safety.stop_distance_m);
  in.front_near_turn = governor.FrontCloserThan(options.tracking.min_front_clearance_m);
  corrector.CorrectFrame(last_mask, pipeline.integrator(), in, pose, st.timings);
}

void Navigator::Impl::IntegrateFrame() {
  const auto t1 = std::chrono::steady_clock::now();
  bool changed = false;
  if (st.localized) {
    const Expected<bool> integrated =
        live.IntegrateFrame(pipeline, last_mask, pose.T_map_base, now);
    if (!integrated)
      SetStatus("frame skipped: " + integrated.error().message);
    else
      changed = *integrated;
  }
  relocalizer.IntegrateFrame(pipeline, last_mask, pose.T_local_odom * pose.T_odom_base);
  st.timings.integrate_ms = MsSince(t1);
  if (changed) ++st.map_version;
}

// Whether the sonar finds an obstacle inside the segmentation's floor reference (see
// NavigatorTuning::skip_frames_facing_obstacle).
bool Navigator::Impl::FacingObstacle() const {
  return options.skip_frames_facing_obstacle && governor.FrontCloserThan(reference_clearance_m);
}

void Navigator::Impl::TrackStep() {
  if (!st.localized) return;
  if (const auto correction = relocalizer.Track(now, pose, st.timings.localize_ms)) {
    ApplyCorrection(*correction);
    replan_requested = follower.HasPath();
  }
}

void Navigator::Impl::ApplyCorrection(const MapCorrection& correction) {
  pose.T_map_odom = correction.T_map_odom;
  pose.T_map_base = pose.T_map_odom * pose.T_odom_base;
  ++st.timings.relocalizations;
  st.localization_confidence = correction.confidence;
}

VelocityCommand Navigator::Impl::ModeCommand(double dt) {
  switch (st.mode) {
    case Mode::kGoTo:
    case Mode::kExplore:
    case Mode::kReturnHome:
      return NavigateStep(dt);
    case Mode::kRecovering:
      return RecoveryCommand();
    case Mode::kLocalizing:
      return LocalizeStep();
    case Mode::kIdle:
    case Mode::kPaused:
    case Mode::kReached:
    case Mode::kFailed:
      break;
  }
  return {};
}

VelocityCommand Navigator::Impl::LocalizeStep() {
  const LocalizeTick tick = relocalizer.Step(now, pose, governor.assessment().front_clearance_m,
                                             st.command.linear_mps, st.timings.localize_ms);
  if (!tick.status.empty()) SetStatus(tick.status);
  if (tick.outcome == LocalizeTick::Outcome::kTimedOut) {
    const std::string& last = relocalizer.last_reason();
    st.mode = st.resume_mode;
    // A robot that started from its estimate goes on with it (the map is where it put it).
    if (estimate_prior) {
      pose.T_map_odom = estimate_prior->T_map_odom;
      pose.T_map_base = pose.T_map_odom * pose.T_odom_base;
      st.localized = true;
      estimate_prior.reset();
    }
    Fail(fmt::format("not localized within {:.0f} s (last match: {}){}",
                     options.relocalization.global_timeout_s, last.empty() ? "none" : last,
                     st.localized ? "; kept the dead-reckoned estimate" : ""));
    return {};
  }
  if (tick.outcome == LocalizeTick::Outcome::kLocalized) {
    ApplyCorrection(tick.correction);
    st.localized = true;
    estimate_prior.reset();
    fix_distance_m = st.distance_driven_m;
    st.mode = st.resume_mode;
    if (Moving(st.mode)) {
      StartGoal(st.mode);
    } else {
      SetStatus("localized");
    }
  }
  return tick.command;
}

void Navigator::Impl::RecordTrajectory() {
  if (st.trajectory.empty() ||
      Distance(st.trajectory.back().translation(), position()) >= options.trajectory_spacing_m ||
      std::abs(AngleDifference(pose.T_map_base.yaw_rad, trajectory_last_yaw)) > 0.2) {
    st.trajectory.push_back(pose.T_map_base);
    trajectory_last_yaw = pose.T_map_base.yaw_rad;
  }
}

}  // namespace floornav::nav
