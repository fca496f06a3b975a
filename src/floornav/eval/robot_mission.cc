#include "floornav/eval/robot_mission.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <thread>

#include "floornav/camera/camera_file.h"
#include "floornav/core/clock.h"
#include "floornav/core/progress.h"
#include "floornav/core/stop_signals.h"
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
                                                   const robot::P2osRobot& base,
                                                   double sonar_max_range_m) {
  if (options.record_dir.empty()) return std::optional<RunRecorder>();
  robot::RecordingHeader header;
  header.source = "robot";
  header.world = robot_name;
  header.camera = camera;
  for (const auto& t : base.SonarLayout()) header.sonar_poses.push_back(t.T_base_sonar);
  header.sonar_max_range_m = sonar_max_range_m;
  auto created = RunRecorder::Create(options.record_dir, header);
  if (!created) return tl::unexpected(Annotate(created.error(), "--record"));
  return std::optional<RunRecorder>(std::move(*created));
}

// Everything one run drives with.
struct RobotSession {
  const RobotMissionOptions& options;
  RobotMissionIo& io;
  nav::Navigator& navigator;
  std::optional<RunRecorder>& recorder;
  Timestamp t0;  // the run's start: rows and the report count from here
};

// The link outage in progress, if any, and the ones before.
struct OutageLog {
  std::optional<Timestamp> since;  // the last SIP before the current outage
  std::vector<LinkOutage> done;
};

// This cycle's sensing on a live link: the odometry (required), the sonar and a frame when
// there are new ones.
Expected<nav::SensorInputs> Sense(RobotSession& s, Timestamp now) {
  nav::SensorInputs in;
  in.now = now;
  auto odom = s.io.base.ReadOdometry();
  if (!odom) return tl::unexpected(odom.error());
  in.odometry = *odom;
  if (auto sonar = s.io.base.ReadSonar()) in.sonar = *sonar;
  if (auto frame = s.io.camera.Capture()) in.frame = std::move(*frame);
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

double RunSeconds(const RobotSession& s, Timestamp t) { return ToSeconds(t - s.t0); }

// One cycle while the link is down: the navigator paused and fed nothing new (its clock runs,
// its command stays zero), camera frames dropped (they would be stale on resume), STOP sent
// in case the robot still listens. kTimeout once the outage outlasts max_outage_s.
Expected<void> Hold(RobotSession& s, OutageLog& outages, const robot::Odometry& last_odometry,
                    Timestamp now) {
  const Timestamp since = s.io.base.LostSince().value_or(now);
  if (!outages.since) {
    outages.since = since;
    spdlog::warn(
        "link to the robot lost {:.1f} s into the run: holding (no commands but STOP, no map "
        "updates) for up to {:.0f} s while the driver resynchronises",
        RunSeconds(s, since), s.options.max_outage_s);
    s.navigator.Pause();
  }
  (void)s.io.base.Stop();
  (void)s.io.camera.Capture();
  s.navigator.Update({now, last_odometry, std::nullopt, std::nullopt});
  const double lost_s = ToSeconds(now - *outages.since);
  if (lost_s <= s.options.max_outage_s) return {};
  return MakeError(ErrorCode::kTimeout,
                   "link lost: the robot did not answer for {:.1f} s, longer than the {:.0f} s "
                   "a mission waits (--max-outage); {}. The mission ended; the robot's own "
                   "watchdog stops its motors when commands stop arriving (docs/real-robot.md "
                   "says how to check it is enabled)",
                   lost_s, s.options.max_outage_s, s.io.base.DiagnoseSilence());
}

// The robot answers again after an outage: log it and let the navigator go on.
void Resume(RobotSession& s, OutageLog& outages, Timestamp now) {
  const double lost_s = ToSeconds(now - *outages.since);
  outages.done.push_back({RunSeconds(s, *outages.since), lost_s, true});
  spdlog::warn("link to the robot back after {:.1f} s: resuming", lost_s);
  outages.since.reset();
  s.navigator.Resume();
}

RobotSensorRow SensorRow(const RobotSession& s, Timestamp now, const nav::SensorInputs& in,
                         bool link_up) {
  RobotSensorRow row;
  row.time_s = RunSeconds(s, now);
  row.link_up = link_up;
  row.odometry = in.odometry;
  if (in.sonar) row.sonar_m = in.sonar->ranges_m;
  return row;
}

// What the run's rows and figures collect.
struct DriveLog {
  std::vector<TrajectoryRow>& rows;
  std::vector<RobotSensorRow>& sensors;
  std::vector<double>& cycle_ms;
  OutageLog& outages;
};

// One cycle on a live link: sense, navigate, command, record. Returns whether the navigator
// has finished.
Expected<bool> NavigateCycle(RobotSession& s, Timestamp cycle_start, bool& started,
                             robot::Odometry& last_odometry, DriveLog& log) {
  auto sensed = Sense(s, cycle_start);
  if (!sensed) return tl::unexpected(sensed.error());
  nav::SensorInputs& in = *sensed;
  last_odometry = in.odometry;
  const auto w0 = std::chrono::steady_clock::now();
  const nav::VelocityCommand cmd = s.navigator.Update(in);
  log.cycle_ms.push_back(
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count());
  if (!started) {
    StartTask(s);
    started = true;
  }
  if (auto ok = s.io.base.SetVelocity(cmd.linear_mps, cmd.angular_radps); !ok)
    return tl::unexpected(ok.error());
  if (s.recorder && in.frame) {
    if (auto ok = s.recorder->Add(RunSeconds(s, cycle_start), *in.frame, in.odometry, in.sonar, cmd,
                                  std::nullopt);
        !ok) {
      spdlog::warn("recording stopped: {}", ok.error().ToString());
      s.recorder.reset();
    }
  }
  const nav::NavigatorState state = s.navigator.State();
  log.rows.push_back(
      {RunSeconds(s, cycle_start), "robot", state.T_map_base, state.T_map_base, cmd, state.mode});
  log.sensors.push_back(SensorRow(s, cycle_start, in, true));
  return Finished(state.mode);
}

// The control loop at real time until the navigator finishes, the timeout, an outage too long
// or Ctrl-C; then the robot is stopped. Returns the error that ended the loop, if any.
Expected<void> Drive(RobotSession& s, bool show_progress, DriveLog& log) {
  const RobotMissionOptions& options = s.options;
  Progress progress("robot", static_cast<long>(options.timeout_s / options.control_period_s),
                    stderr, show_progress);
  bool started = false;
  long cycle = 0;
  robot::Odometry last_odometry;
  Expected<void> failure{};
  // Ctrl-C or SIGTERM end the loop at the next cycle; a second one too (never at once: the
  // robot must be stopped below).
  const StopSignals stop(StopSignals::SecondSignal::kSameAsFirst);
  while (RunSeconds(s, s.io.clock.Now()) < options.timeout_s && !StopSignals::Requested()) {
    const Timestamp cycle_start = s.io.clock.Now();
    if (auto ok = s.io.base.Service(); !ok) {
      failure = ok;
      break;
    }
    bool finished = false;
    if (!s.io.base.connected()) {
      if (auto held = Hold(s, log.outages, last_odometry, cycle_start); !held) {
        failure = held;
        break;
      }
      const nav::NavigatorState state = s.navigator.State();
      log.rows.push_back({RunSeconds(s, cycle_start), "robot", state.T_map_base, state.T_map_base,
                          state.command, state.mode});
      log.sensors.push_back(SensorRow(s, cycle_start, {cycle_start, last_odometry, {}, {}}, false));
    } else {
      if (log.outages.since) Resume(s, log.outages, cycle_start);
      auto done = NavigateCycle(s, cycle_start, started, last_odometry, log);
      if (!done) {
        failure = tl::unexpected(done.error());
        break;
      }
      finished = started && *done;
    }
    if (++cycle % 10 == 0) progress.Update(cycle, s.navigator.State().status_text);
    if (finished) break;
    s.io.wait_until(cycle_start + FromSeconds(options.control_period_s));
  }
  if (log.outages.since) {  // ended while the link was down: too long, the timeout, Ctrl-C
    const Timestamp since = *log.outages.since;
    log.outages.done.push_back({RunSeconds(s, since), ToSeconds(s.io.clock.Now() - since), false});
  }
  (void)s.io.base.Stop();
  (void)s.io.base.Service();
  if (s.recorder) (void)s.recorder->Close();
  progress.Finish(s.navigator.State().status_text);
  return failure;
}

// The link's counters over a run of `seconds`.
RobotLinkReport LinkReport(const robot::P2osRobot& base, int baud, double seconds,
                           std::vector<LinkOutage> outages) {
  const robot::P2osStats& st = base.stats();
  RobotLinkReport r;
  r.baud = baud;
  r.packets = st.packets;
  r.bytes_received = st.bytes_received;
  r.bytes_sent = st.bytes_sent;
  r.checksum_errors = st.bad_checksums;
  r.checksum_storms = st.checksum_storms;
  r.skipped_bytes = st.skipped_bytes;
  r.resyncs = st.resyncs;
  r.odometry_rebases = st.odometry_rebases;
  r.sips = st.sips;
  r.sonar_readings = st.sonar_readings;
  if (seconds > 0) {
    r.sip_rate_hz = st.sips / seconds;
    const std::size_t transducers = std::max<std::size_t>(1, base.SonarLayout().size());
    r.sonar_rate_hz = static_cast<double>(st.sonar_readings) / transducers / seconds;
    if (baud > 0) r.link_load = 10.0 * static_cast<double>(st.bytes_received) / seconds / baud;
  }
  r.outages = std::move(outages);
  return r;
}

}  // namespace

nlohmann::json ToJson(const RobotLinkReport& l) {
  nlohmann::json outages = nlohmann::json::array();
  for (const auto& o : l.outages)
    outages.push_back(
        {{"start_s", o.start_s}, {"duration_s", o.duration_s}, {"recovered", o.recovered}});
  return {{"baud", l.baud},
          {"packets", l.packets},
          {"bytes_received", l.bytes_received},
          {"bytes_sent", l.bytes_sent},
          {"checksum_errors", l.checksum_errors},
          {"checksum_storms", l.checksum_storms},
          {"skipped_bytes", l.skipped_bytes},
          {"resyncs", l.resyncs},
          {"odometry_rebases", l.odometry_rebases},
          {"sips", l.sips},
          {"sip_rate_hz", l.sip_rate_hz},
          {"sonar_readings", l.sonar_readings},
          {"sonar_rate_hz", l.sonar_rate_hz},
          {"link_load", l.link_load},
          {"outages", outages}};
}

nlohmann::json ToJson(const RobotMissionReport& r) {
  return {{"reached", r.reached},  {"status", r.status},
          {"time_s", r.time_s},    {"distance_m", r.distance_m},
          {"frames", r.frames},    {"median_cycle_ms", r.median_cycle_ms},
          {"robot", r.robot_name}, {"link", ToJson(r.link)}};
}

Expected<RobotMissionRun> DriveRobotMission(const RobotMissionOptions& options,
                                            const RunConfig& config,
                                            const camera::FloorCamera& camera, RobotMissionIo& io,
                                            bool show_progress) {
  RobotMissionRun run;
  RobotMissionReport& report = run.report;
  if (auto ok = nav::Validate(config.nav); !ok) return tl::unexpected(ok.error());
  report.robot_name = io.base.identity().name;
  nav::Navigator navigator(camera, config.nav, io.base.SonarLayout());
  auto recorder =
      StartRecorder(options, report.robot_name, camera, io.base, config.p2os.sonar_max_range_m);
  if (!recorder) {
    (void)io.base.Stop();
    return tl::unexpected(recorder.error());
  }
  const Timestamp t0 = io.clock.Now();
  std::vector<double> cycle_ms;
  OutageLog outages;
  RobotSession session{options, io, navigator, *recorder, t0};
  DriveLog log{run.rows, run.sensors, cycle_ms, outages};
  run.outcome = Drive(session, show_progress, log);
  const nav::NavigatorState s = navigator.State();
  report.reached = s.mode == nav::Mode::kReached;
  report.status = run.outcome ? s.status_text : run.outcome.error().ToString();
  report.time_s = ToSeconds(io.clock.Now() - t0);
  report.distance_m = s.distance_driven_m;
  report.frames = static_cast<int>(s.timings.frames);
  report.median_cycle_ms = internal::Median(cycle_ms);
  report.link = LinkReport(io.base, io.baud, report.time_s, outages.done);
  run.map = navigator.MapSnapshot();
  run.trajectory = s.trajectory;
  run.path = s.path.waypoints;
  if (options.goal) run.goals.push_back(*options.goal);
  run.robot = s.T_map_base;
  run.robot_radius_m = robot::BoundingRadiusM(config.robot.footprint);
  return run;
}

Expected<RobotMissionRun> RunRobotMission(const RobotMissionOptions& options,
                                          const RunConfig& config, bool show_progress) {
  if (auto ok = nav::Validate(config.nav); !ok) return tl::unexpected(ok.error());
  auto file = LoadRobotCamera(options.camera_file, config.camera);
  if (!file) return tl::unexpected(file.error());
  SteadyClock clock;
  auto link = robot::OpenSerialPort(options.device, options.baud);
  if (!link) return tl::unexpected(link.error());
  robot::P2osRobot base(std::move(*link), clock, config.p2os);
  auto sleep_a_bit = [] { std::this_thread::sleep_for(std::chrono::milliseconds(20)); };
  if (auto ok = base.Connect(FromSeconds(10.0), sleep_a_bit); !ok)
    return tl::unexpected(Annotate(
        ok.error(),
        fmt::format("connecting to the robot on {} at {} baud", options.device, options.baud)));
  auto camera_source = robot::OpenCvCameraSource::Open(options.camera_device, clock);
  if (!camera_source) {
    (void)base.Stop();
    return tl::unexpected(camera_source.error());
  }
  RobotMissionIo io{clock, base, **camera_source,
                    [&clock](Timestamp until) {
                      while (clock.Now() < until)
                        std::this_thread::sleep_for(std::chrono::milliseconds(2));
                    },
                    options.baud};
  return DriveRobotMission(options, config, file->camera, io, show_progress);
}

}  // namespace floornav::eval
