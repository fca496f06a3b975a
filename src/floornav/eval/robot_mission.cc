#include "floornav/eval/robot_mission.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <memory>
#include <thread>

#include "floornav/camera/camera_file.h"
#include "floornav/core/clock.h"
#include "floornav/core/progress.h"
#include "floornav/eval/internal/report_json.h"
#include "floornav/eval/phase.h"
#include "floornav/eval/run_recorder.h"
#include "floornav/nav/navigator.h"
#include "floornav/robot/byte_link.h"
#include "floornav/robot/camera_sources.h"
#include "floornav/robot/p2os_robot.h"
#include "floornav/robot/robot_model.h"

namespace floornav::eval {

namespace {

std::atomic<bool> g_interrupted{false};
void OnInterrupt(int) { g_interrupted = true; }

// The camera file; kConfig when it lacks the floor-to-robot calibration (phase 2).
Expected<camera::CameraFile> LoadRobotCamera(const std::string& path,
                                             const camera::CameraOptions& options) {
  auto file = camera::LoadCameraFile(path, options.file);
  if (!file) return tl::unexpected(file.error());
  if (!file->has_floor_to_base)
    return MakeError(ErrorCode::kConfig,
                     "{}: the camera file has no floor-to-robot calibration (run `floornav "
                     "calibrate robot` first, docs/real-robot.md)",
                     path);
  return file;
}

// A recorder for the run in options.record_dir (none when it is empty).
Expected<std::optional<RunRecorder>> StartRecorder(const RobotMissionOptions& options,
                                                   const std::string& robot_name,
                                                   const camera::FloorCamera& camera,
                                                   const robot::P2osRobot& base) {
  if (options.record_dir.empty()) return std::optional<RunRecorder>();
  robot::RecordingHeader header;
  header.source = "robot";
  header.world = robot_name;
  header.camera = camera;
  for (const auto& t : base.SonarLayout()) header.sonar_poses.push_back(t.T_base_sonar);
  header.sonar_max_range_m = robot::P2osOptions{}.sonar_max_range_m;
  auto created = RunRecorder::Create(options.record_dir, header);
  if (!created) return tl::unexpected(Annotate(created.error(), "--record"));
  return std::optional<RunRecorder>(std::move(*created));
}

// Everything one run drives with.
struct RobotSession {
  const RobotMissionOptions& options;
  SteadyClock& clock;
  robot::P2osRobot& base;
  robot::CameraSource& camera;
  nav::Navigator& navigator;
  std::optional<RunRecorder>& recorder;
  Timestamp t0;  // the run's start: rows and the report count from here
};

// This cycle's sensing: the link serviced, the odometry (required), the sonar and a frame
// when there are new ones.
Expected<nav::SensorInputs> Sense(RobotSession& s, Timestamp now) {
  if (auto ok = s.base.Service(); !ok) return tl::unexpected(ok.error());
  nav::SensorInputs in;
  in.now = now;
  auto odom = s.base.ReadOdometry();
  if (!odom) return tl::unexpected(odom.error());
  in.odometry = *odom;
  if (auto sonar = s.base.ReadSonar()) in.sonar = *sonar;
  if (auto frame = s.camera.Capture()) in.frame = std::move(*frame);
  return in;
}

// After the first cycle: the start is the map origin; then the goal or exploring.
void StartTask(RobotSession& s) {
  s.navigator.SetPose({});
  if (s.options.explore) {
    s.navigator.Explore();
  } else if (s.options.goal) {
    (void)s.navigator.SetGoal(*s.options.goal);
  }
}

// The control loop at real time until the navigator finishes, the timeout or Ctrl-C; then the
// robot is stopped. Fills the rows; returns the error that ended the loop, if any.
Expected<void> Drive(RobotSession& s, bool show_progress, std::vector<TrajectoryRow>& rows,
                     std::vector<double>& cycle_ms) {
  const RobotMissionOptions& options = s.options;
  const Timestamp t0 = s.t0;
  Progress progress("robot", static_cast<long>(options.timeout_s / options.control_period_s),
                    stderr, show_progress);
  bool started = false;
  long cycle = 0;
  Expected<void> failure{};
  g_interrupted = false;
  auto previous_handler = std::signal(SIGINT, OnInterrupt);
  while (ToSeconds(s.clock.Now() - t0) < options.timeout_s && !g_interrupted) {
    const Timestamp cycle_start = s.clock.Now();
    auto sensed = Sense(s, cycle_start);
    if (!sensed) {
      failure = tl::unexpected(sensed.error());
      break;
    }
    nav::SensorInputs& in = *sensed;
    const auto w0 = std::chrono::steady_clock::now();
    const nav::VelocityCommand cmd = s.navigator.Update(in);
    cycle_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count());
    if (!started) {
      StartTask(s);
      started = true;
    }
    if (auto ok = s.base.SetVelocity(cmd.linear_mps, cmd.angular_radps); !ok) {
      failure = ok;
      break;
    }
    if (s.recorder && in.frame) {
      if (auto ok = s.recorder->Add(ToSeconds(cycle_start - t0), *in.frame, in.odometry, in.sonar,
                                    cmd, std::nullopt);
          !ok) {
        spdlog::warn("recording stopped: {}", ok.error().ToString());
        s.recorder.reset();
      }
    }
    const nav::NavigatorState state = s.navigator.State();
    rows.push_back({ToSeconds(cycle_start - t0), "robot", state.T_map_base, state.T_map_base, cmd,
                    state.mode});
    if (++cycle % 10 == 0) progress.Update(cycle, state.status_text);
    if (started && Finished(state.mode)) break;
    const Timestamp next = cycle_start + FromSeconds(options.control_period_s);
    while (s.clock.Now() < next) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  (void)s.base.Stop();
  (void)s.base.Service();
  std::signal(SIGINT, previous_handler);
  if (s.recorder) (void)s.recorder->Close();
  progress.Finish(s.navigator.State().status_text);
  return failure;
}

}  // namespace

nlohmann::json ToJson(const RobotMissionReport& r) {
  return {{"reached", r.reached}, {"status", r.status},
          {"time_s", r.time_s},   {"distance_m", r.distance_m},
          {"frames", r.frames},   {"median_cycle_ms", r.median_cycle_ms},
          {"robot", r.robot_name}};
}

Expected<RobotMissionRun> RunRobotMission(const RobotMissionOptions& options,
                                          const RunConfig& config, bool show_progress) {
  RobotMissionRun run;
  RobotMissionReport& report = run.report;
  if (auto ok = nav::Validate(config.nav); !ok) return tl::unexpected(ok.error());
  auto file = LoadRobotCamera(options.camera_file, config.camera);
  if (!file) return tl::unexpected(file.error());
  SteadyClock clock;
  auto link = robot::OpenSerialPort(options.device, options.baud);
  if (!link) return tl::unexpected(link.error());
  robot::P2osRobot base(std::move(*link), clock, robot::P2osOptions{});
  auto sleep_a_bit = [] { std::this_thread::sleep_for(std::chrono::milliseconds(20)); };
  if (auto ok = base.Connect(FromSeconds(10.0), sleep_a_bit); !ok)
    return tl::unexpected(Annotate(ok.error(), "connecting to the robot on " + options.device));
  report.robot_name = base.identity().name;
  auto camera_source = robot::OpenCvCameraSource::Open(options.camera_device, clock);
  if (!camera_source) {
    (void)base.Stop();
    return tl::unexpected(camera_source.error());
  }
  nav::Navigator navigator(file->camera, config.nav, base.SonarLayout());
  auto recorder = StartRecorder(options, report.robot_name, file->camera, base);
  if (!recorder) {
    (void)base.Stop();
    return tl::unexpected(recorder.error());
  }
  const Timestamp t0 = clock.Now();
  std::vector<double> cycle_ms;
  RobotSession session{options, clock, base, **camera_source, navigator, *recorder, t0};
  run.outcome = Drive(session, show_progress, run.rows, cycle_ms);
  const nav::NavigatorState s = navigator.State();
  report.reached = s.mode == nav::Mode::kReached;
  report.status = run.outcome ? s.status_text : run.outcome.error().ToString();
  report.time_s = ToSeconds(clock.Now() - t0);
  report.distance_m = s.distance_driven_m;
  report.frames = static_cast<int>(s.timings.frames);
  report.median_cycle_ms = internal::Median(cycle_ms);
  run.map = navigator.MapSnapshot();
  run.trajectory = s.trajectory;
  run.path = s.path.waypoints;
  if (options.goal) run.goals.push_back(*options.goal);
  run.robot = s.T_map_base;
  run.robot_radius_m = robot::BoundingRadiusM(config.robot.footprint);
  return run;
}

}  // namespace floornav::eval
