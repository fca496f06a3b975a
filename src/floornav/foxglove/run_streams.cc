#include "floornav/foxglove/run_streams.h"

#include <spdlog/spdlog.h>

#include <thread>

namespace floornav::foxglove {

void GoalQueue::Push(const Pose2& goal_map) {
  std::lock_guard lock(mutex_);
  if (pending_) ++replaced_;
  pending_ = goal_map;
  ++received_;
}

std::optional<Pose2> GoalQueue::Take() {
  std::lock_guard lock(mutex_);
  std::optional<Pose2> goal = pending_;
  pending_.reset();
  return goal;
}

std::uint64_t GoalQueue::received() const {
  std::lock_guard lock(mutex_);
  return received_;
}

std::uint64_t GoalQueue::replaced() const {
  std::lock_guard lock(mutex_);
  return replaced_;
}

Expected<void> Validate(const RunStreamsOptions& o) {
  if (o.foxglove_port < -1 || o.foxglove_port > 65535)
    return MakeError(ErrorCode::kInvalidArgument, "the Foxglove port must be in [0, 65535]");
  if (!(o.time_scale >= 0.0 && o.time_scale <= 1000.0))
    return MakeError(ErrorCode::kInvalidArgument, "the time scale must be in [0, 1000]");
  if (auto ok = Validate(o.bridge); !ok) return ok;
  return Validate(o.mcap);
}

Expected<std::unique_ptr<RunStreams>> RunStreams::Open(RunStreamsOptions options, CameraInfo camera,
                                                       robot::RecordingHeader header) {
  if (auto ok = Validate(options); !ok) return tl::unexpected(ok.error());
  auto streams = std::unique_ptr<RunStreams>(new RunStreams());
  std::vector<robot::SonarTransducer> layout;
  for (const Pose2& p : header.sonar_poses) layout.push_back({p});
  if (!options.mcap_path.empty()) {
    auto recorder = McapRecorder::Open(options.mcap_path, options.mcap, options.bridge, camera,
                                       layout, /*with_inputs=*/true);
    if (!recorder) return tl::unexpected(recorder.error());
    streams->recorder_ = std::move(*recorder);
  }
  streams->goals_ = std::make_shared<GoalQueue>();
  if (options.foxglove_port >= 0) {
    WsServerOptions server = options.server;
    server.port = options.foxglove_port;
    // The network thread only queues the goal; the control loop applies it (TakeGoal).
    auto bridge =
        FoxgloveBridge::Start(options.bridge, server, std::move(camera), layout,
                              [goals = streams->goals_](const Pose2& goal) { goals->Push(goal); });
    if (!bridge) return tl::unexpected(bridge.error());
    streams->bridge_ = std::move(*bridge);
  }
  streams->options_ = std::move(options);
  streams->header_ = std::move(header);
  return streams;
}

RunStreams::~RunStreams() { (void)Finish(); }

void RunStreams::OnCycle(const CycleView& c) {
  if (finished_) return;
  const double t = ToSeconds(c.inputs.now);
  const bool with_map = t >= next_map_s_;
  if (with_map) next_map_s_ = t + 1.0 / options_.bridge.map_rate_hz;
  const bool new_frame = c.inputs.frame.has_value();
  RobotFrame view = FrameFromNavigator(c.navigator, t, new_frame, with_map, c.inputs.sonar);
  view.true_pose = c.true_pose;
  ++cycles_;
  if (recorder_) Record(c, view);
  if (bridge_) {
    bridge_->Submit(std::move(view));
    Pace(t);
  }
}

void RunStreams::Record(const CycleView& c, const RobotFrame& view) {
  Expected<void> ok;
  if (!header_recorded_) {
    if (c.sonar_layout) {
      header_.sonar_poses.clear();
      for (const auto& t : *c.sonar_layout) header_.sonar_poses.push_back(t.T_base_sonar);
    }
    ok = recorder_->RecordHeader(header_);
    header_recorded_ = true;
  }
  if (ok) ok = recorder_->Record(view);
  if (ok && c.inputs.frame) {
    robot::RecordedFrame rec;
    rec.index = frame_index_;
    rec.time_s = ToSeconds(c.inputs.now);
    rec.odom_pose = c.inputs.odometry.T_odom_base;
    if (c.inputs.sonar) rec.sonar_ranges_m = c.inputs.sonar->ranges_m;
    rec.command = std::make_pair(c.command.linear_mps, c.command.angular_radps);
    rec.true_pose = c.true_pose;
    rec.collisions = c.collisions;
    ok = recorder_->RecordInputs(std::move(rec), c.inputs.frame->bgr, {});
    if (ok) ++frame_index_;
  }
  if (!ok) {  // a full disk must not stop the robot: the recording ends here, Finish says why
    record_status_ = ok;
    spdlog::warn("the MCAP recording stopped: {}", ok.error().ToString());
    (void)recorder_->Finish();
    recorder_.reset();
  }
}

void RunStreams::Pace(double time_s) {
  if (options_.time_scale <= 0) return;
  if (!start_time_s_) {
    start_time_s_ = time_s;
    start_wall_ = std::chrono::steady_clock::now();
    return;
  }
  const auto due =
      start_wall_ +
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>((time_s - *start_time_s_) / options_.time_scale));
  std::this_thread::sleep_until(due);
}

std::optional<Pose2> RunStreams::TakeGoal() {
  auto goal = goals_->Take();
  if (goal) ++goals_applied_;
  return goal;
}

Expected<void> RunStreams::Finish() {
  if (finished_) return *finished_;
  Expected<void> result = record_status_;
  if (recorder_) {
    auto ok = recorder_->Finish();
    if (result && !ok) result = ok;
  }
  if (bridge_) bridge_->Stop();
  finished_ = result;
  return result;
}

std::string RunStreams::LiveUrl() const { return bridge_ ? bridge_->Url() : std::string(); }
int RunStreams::LivePort() const { return bridge_ ? bridge_->port() : -1; }

RunStreamsStats RunStreams::Stats() const {
  RunStreamsStats s;
  s.cycles = cycles_;
  s.frames_recorded = static_cast<std::uint64_t>(frame_index_);
  if (recorder_) s.mcap_bytes = recorder_->bytes_written();
  s.goals_received = goals_->received();
  s.goals_applied = goals_applied_;
  if (bridge_) s.live = bridge_->Stats();
  if (!record_status_) s.record_error = record_status_.error().ToString();
  return s;
}

}  // namespace floornav::foxglove
