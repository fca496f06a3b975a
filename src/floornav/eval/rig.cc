#include "floornav/eval/rig.h"

#include <algorithm>
#include <chrono>
#include <utility>

#include "floornav/core/config.h"
#include "floornav/robot/recording.h"
#include "floornav/robot/robot_model.h"

namespace floornav::eval {

double PictureRadiusM(const sim::Simulator& sim) {
  const sim::DiffDriveOptions& d = sim.options().drive;
  return robot::BoundingRadiusM(
      {d.footprint_front_m, d.footprint_rear_m, d.footprint_half_width_m});
}

Expected<std::unique_ptr<Rig>> Rig::Create(const sim::World& world,
                                           const sim::SimulatorOptions& sim_options,
                                           const nav::NavigatorOptions& nav_options,
                                           const camera::FloorCamera& camera,
                                           const std::string& robot_kind, double control_period_s,
                                           int frame_every) {
  auto rig = std::unique_ptr<Rig>(new Rig());
  if (auto ok = sim::Validate(sim_options); !ok)
    return tl::unexpected(Annotate(ok.error(), "sim options"));
  rig->sim_ = std::make_unique<sim::Simulator>(world, sim_options);
  rig->period_ = FromSeconds(control_period_s);
  rig->frame_every_ = std::max(1, frame_every);
  rig->base_ = rig->sim_.get();
  if (robot_kind == "p2os-sim") {
    Rig* r = rig.get();
    auto robot = sim::P2osSimRobot::Create(*rig->sim_, rig->clock_, [r] {
      r->sim_->Step(FromSeconds(0.01));
      r->clock_.Set(r->sim_->Now());
    });
    if (!robot) return tl::unexpected(Annotate(robot.error(), "p2os-sim"));
    rig->p2os_ = std::move(*robot);
    rig->base_ = rig->p2os_.get();
  } else if (robot_kind != "sim") {
    return MakeError(ErrorCode::kUnsupported,
                     "--robot {}: a simulated mission runs on 'sim' or 'p2os-sim'", robot_kind);
  }
  rig->nav_ = std::make_unique<nav::Navigator>(camera, nav_options, rig->base_->SonarLayout());
  return rig;
}

void Rig::Cycle(const std::string& phase, std::optional<double> turn_radps) {
  nav::SensorInputs in;
  in.now = sim_->Now();
  // The estimate this cycle makes is of this instant: the row pairs it with this true pose.
  true_pose_at_estimate_ = sim_->TruePose();
  const double sensed_s = sim_->TimeS();
  if (auto odom = base_->ReadOdometry()) {
    in.odometry = *odom;
    last_odom_ = *odom;
  } else {
    in.odometry = last_odom_;
  }
  if (auto sonar = base_->ReadSonar()) in.sonar = *sonar;
  if (cycle_ % frame_every_ == 0) {
    if (auto frame = sim_->Capture()) in.frame = std::move(*frame);
  }
  if (hooks_.next_goal) {
    if (auto goal = hooks_.next_goal()) (void)nav_->SetGoal(*goal);  // a failure is its status
  }
  const auto t0 = std::chrono::steady_clock::now();
  nav::VelocityCommand cmd = nav_->Update(in);
  cycle_ms_.push_back(
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  if (turn_radps) cmd = {0.0, *turn_radps};
  (void)base_->SetVelocity(cmd.linear_mps, cmd.angular_radps);
  if (recorder_ && in.frame) Record(in, cmd);
  if (hooks_.after_cycle) hooks_.after_cycle(*this, in, cmd);
  sim_->Step(period_);
  clock_.Set(sim_->Now());
  if (p2os_) (void)p2os_->Pump();
  rows_.push_back(MakeRow(phase, sensed_s, cmd));
  ++cycle_;
}

TrajectoryRow Rig::MakeRow(const std::string& phase, double sensed_s, nav::VelocityCommand cmd) {
  const nav::NavigatorState s = nav_->State();
  TrajectoryRow row{sensed_s, phase, true_pose_at_estimate_, s.T_map_base, cmd, s.mode};
  if (s.timings.track_accepted > last_timings_.track_accepted)
    row.track_yaw_correction = s.last_track.correction_yaw_rad;
  if (s.timings.floor_odometry_accepted > last_timings_.floor_odometry_accepted)
    row.floor_yaw_correction = s.last_floor_motion.yaw_correction_rad;
  else if (s.timings.frames > last_timings_.frames && nav_->options().floor_odometry.enabled)
    row.floor_refusal = s.last_floor_motion.reason;
  if (s.timings.wall_heading_corrections > last_timings_.wall_heading_corrections)
    row.wall_yaw_correction = s.last_wall_heading.correction_rad;
  last_timings_ = s.timings;
  if (s.status_text != last_status_) row.status = last_status_ = s.status_text;
  return row;
}

void Rig::StartNavigatorOnTheTruth() {
  if (auto odom = base_->ReadOdometry()) last_odom_ = *odom;
  nav_->Update({sim_->Now(), last_odom_, std::nullopt, std::nullopt});
  true_pose_at_estimate_ = sim_->TruePose();
  nav_->SetPose(true_pose_at_estimate_);
}

void Rig::ResetNavigator(const camera::FloorCamera& camera, const nav::NavigatorOptions& options) {
  nav_ = std::make_unique<nav::Navigator>(camera, options, base_->SonarLayout());
  last_timings_ = {};
  last_status_.clear();
  StartNavigatorOnTheTruth();
}

Expected<void> Rig::StartRecording(const std::string& dir,
                                   const sim::SimulatorOptions& sim_options) {
  robot::RecordingHeader header;
  header.source = p2os_ ? "sim (p2os-sim robot)" : "sim";
  header.world = sim_->world().name;
  header.camera = sim_->TrueCamera();
  header.camera_options_yaml = config::DumpYaml(sim_options.camera);
  for (const auto& t : base_->SonarLayout()) header.sonar_poses.push_back(t.T_base_sonar);
  header.sonar_max_range_m = sim_options.sonar.max_range_m;
  auto recorder = RunRecorder::Create(dir, header);
  if (!recorder) return tl::unexpected(recorder.error());
  recorder_ = std::make_unique<RunRecorder>(std::move(*recorder));
  return {};
}

Expected<int> Rig::FinishRecording() {
  if (!recorder_) return record_status_ ? Expected<int>(0) : tl::unexpected(record_status_.error());
  if (auto ok = recorder_->Close(); !ok) return tl::unexpected(ok.error());
  const int frames = recorder_->frames();
  recorder_.reset();
  if (!record_status_) return tl::unexpected(record_status_.error());
  return frames;
}

void Rig::Record(const nav::SensorInputs& in, nav::VelocityCommand cmd) {
  auto ok = recorder_->Add(ToSeconds(in.now), *in.frame, in.odometry, in.sonar, cmd,
                           SimTruth{sim_->TruePose(), sim_->CollisionCount()});
  if (!ok) {  // a full disk must not stop the robot: the run goes on, the report says why
    record_status_ = ok;
    (void)recorder_->Close();
    recorder_.reset();
  }
}

}  // namespace floornav::eval
