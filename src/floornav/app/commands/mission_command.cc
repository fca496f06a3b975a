#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <memory>
#include <string>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/app/mission_files.h"
#include "floornav/core/config.h"
#include "floornav/core/json_text.h"
#include "floornav/core/log.h"
#include "floornav/core/stop_signals.h"
#include "floornav/eval/mission.h"
#include "floornav/eval/robot_mission.h"
#include "floornav/foxglove/run_streams.h"
#include "floornav/sim/camera_model.h"
#include "floornav/sim/simulator.h"

namespace floornav::app {
namespace {

// "x,y" in metres.
Expected<Point2> ParsePoint(const std::string& text, const std::string& flag) {
  const auto comma = text.find(',');
  try {
    if (comma == std::string::npos) throw std::invalid_argument("no comma");
    std::size_t used_x = 0, used_y = 0;
    const std::string xs = text.substr(0, comma), ys = text.substr(comma + 1);
    const double x = std::stod(xs, &used_x);
    const double y = std::stod(ys, &used_y);
    if (used_x != xs.size() || used_y != ys.size() || !std::isfinite(x) || !std::isfinite(y))
      throw std::invalid_argument("trailing");
    return Point2{x, y};
  } catch (const std::exception&) {
    return MakeError(ErrorCode::kUsage, "{} {}: expected x,y in metres (e.g. 3.5,-1.2)", flag,
                     text);
  }
}

// A world goal's name: a letter, then letters, digits and underscores.
bool IsGoalName(const std::string& text) {
  if (text.empty() || !std::isalpha(static_cast<unsigned char>(text[0]))) return false;
  return std::all_of(text.begin(), text.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
}

// A goal flag: x,y or a world goal's name (RunMission says when the world has no such goal).
struct GoalFlag {
  std::optional<Point2> point;
  std::optional<std::string> name;
  bool given() const { return point || name; }
};

Expected<GoalFlag> ParseGoalFlag(const std::string& text, const std::string& flag) {
  GoalFlag g;
  if (IsGoalName(text)) {
    g.name = text;
  } else if (!text.empty()) {
    auto p = ParsePoint(text, flag);
    if (!p) return tl::unexpected(p.error());
    g.point = *p;
  }
  return g;
}

struct MissionArgs {
  eval::MissionOptions flags;  // the flags' values; applied over the config's `mission:` section
  std::string goal;
  std::string second_goal;
  bool no_kidnap = false;
  bool no_progress = false;
  std::string camera;
  std::string camera_device = "0";
  int baud = 9600;
  double max_outage_s = eval::RobotMissionOptions{}.max_outage_s;
  std::string out_dir = "out/mission";
  foxglove::RunStreamsOptions streams = [] {
    foxglove::RunStreamsOptions o;
    o.time_scale = 1.0;  // a live view in real time
    return o;
  }();  // --mcap, --foxglove-port and their options
  // The flags that were given override the config.
  CLI::Option* world = nullptr;
  CLI::Option* explore = nullptr;
  CLI::Option* robot = nullptr;
  CLI::Option* record = nullptr;
  CLI::Option* seed = nullptr;
  CLI::Option* timeout = nullptr;
  CLI::Option* autosave = nullptr;
  CLI::Option* map = nullptr;
  CLI::Option* kidnap_spot = nullptr;
  CLI::Option* exact_camera_fallback = nullptr;
};

// The config's mission options with the given flags applied over them.
Expected<eval::MissionOptions> ApplyFlags(const MissionArgs& a, eval::MissionOptions o) {
  auto goal = ParseGoalFlag(a.goal, "--goal");
  if (!goal) return tl::unexpected(goal.error());
  auto second = ParseGoalFlag(a.second_goal, "--second-goal");
  if (!second) return tl::unexpected(second.error());
  if (goal->given()) {
    o.goal = goal->point;
    o.goal_name = goal->name;
    o.explore = false;
  }
  if (second->given()) {
    o.second_goal = second->point;
    o.second_goal_name = second->name;
  }
  if (a.world->count()) o.world = a.flags.world;
  if (a.explore->count()) o.explore = true;
  if (a.robot->count()) o.robot = a.flags.robot;
  if (a.record->count()) o.record_dir = a.flags.record_dir;
  if (a.seed->count()) o.seed = a.flags.seed;
  if (a.timeout->count()) o.phase_timeout_s = a.flags.phase_timeout_s;
  if (a.autosave->count()) o.autosave_period_s = a.flags.autosave_period_s;
  if (a.map->count()) o.reference_map = a.flags.reference_map;
  if (a.kidnap_spot->count()) o.kidnap_spot = a.flags.kidnap_spot;
  if (a.exact_camera_fallback->count()) o.exact_camera_fallback = true;
  if (!a.camera.empty()) o.camera_file = a.camera;
  if (a.no_kidnap) o.kidnap = false;
  return o;
}

void AddMissionFlags(CLI::App& cmd, MissionArgs& a) {
  a.world = cmd.add_option("--world", a.flags.world,
                           "office, a world YAML or a ROS map YAML used as the world")
                ->capture_default_str();
  auto* goal = cmd.add_option("--goal", a.goal,
                              "first goal: x,y in metres (world frame) or the name of one of the "
                              "world's goals (office: corridor_end, room_sw, room_se, ...)");
  a.explore = cmd.add_flag("--explore", a.flags.explore,
                           "explore (nav.explore.strategy) instead of going to a goal");
  goal->excludes(a.explore);
  cmd.add_option("--second-goal", a.second_goal,
                 "goal after the kidnapping: x,y or a world goal's name");
  a.robot = cmd.add_option("--robot", a.flags.robot,
                           "sim (the simulator directly) or p2os-sim (the simulator behind the "
                           "P2OS emulator and floornav's P2OS driver)")
                ->capture_default_str();
  cmd.add_option("--camera", a.camera,
                 "camera file: skip the calibration phase (required with --robot p2os:DEVICE)");
  cmd.add_option("--camera-device", a.camera_device,
                 "real robot: OpenCV capture (V4L2 index, /dev/videoN or a video file)")
      ->capture_default_str();
  cmd.add_option("--baud", a.baud, "real robot: serial baud rate")->capture_default_str();
  cmd.add_option("--max-outage", a.max_outage_s,
                 "real robot: seconds a lost link is waited for (the robot holds) before the "
                 "mission ends")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--out", a.out_dir, "output folder")->capture_default_str();
  a.record = cmd.add_option("--record", a.flags.record_dir,
                            "also record the run in this folder: camera frames with odometry, "
                            "sonar and commands (docs/recording-format.md; `floornav replay` "
                            "re-runs it)");
  a.seed = cmd.add_option("--seed", a.flags.seed, "random goals and kidnapping pose")
               ->capture_default_str();
  a.timeout = cmd.add_option("--timeout", a.flags.phase_timeout_s, "simulated seconds per phase")
                  ->check(CLI::PositiveNumber)
                  ->capture_default_str();
  a.map = cmd.add_option("--map", a.flags.reference_map,
                         "a known map of the world (ROS map YAML in the world's frame, e.g. the "
                         "map.yaml an --explore mission wrote): the navigator plans and corrects "
                         "its pose with it from the start and relocalizes against it after the "
                         "kidnapping");
  cmd.add_flag("--no-kidnap", a.no_kidnap, "skip phase 3 (kidnapping and relocalization)");
  a.exact_camera_fallback =
      cmd.add_flag("--exact-camera-fallback", a.flags.exact_camera_fallback,
                   "simulated robots: when the calibration in the simulator fails or misses its "
                   "limits, run on the simulator's exact camera instead (default: a failed "
                   "calibration ends the mission, a poor one is used and reported)");
  a.kidnap_spot = cmd.add_option("--kidnap-spot", a.flags.kidnap_spot,
                                 "where phase 3 carries the robot: known (a place the map it "
                                 "relocalizes in knows well) or random (any clear reachable "
                                 "place; one it cannot recognise is a failed relocalization)")
                      ->check(CLI::IsMember({"known", "random"}))
                      ->capture_default_str();
  a.autosave = cmd.add_option("--autosave", a.flags.autosave_period_s,
                              "write map, trajectory and report (\"complete\": false) into --out "
                              "every this many simulated seconds while driving (0: only at the "
                              "end)")
                   ->check(CLI::NonNegativeNumber)
                   ->capture_default_str();
  cmd.add_option("--mcap", a.streams.mcap_path,
                 "also record the run to this MCAP file (Foxglove's channels and the raw inputs "
                 "`floornav replay` reads; docs/foxglove.md)");
  cmd.add_option("--foxglove-port", a.streams.foxglove_port,
                 "serve the run live to Foxglove (foxglove.websocket.v1) on this port (0: any "
                 "free port); a goal published on /goal is driven to");
  cmd.add_option("--bind", a.streams.server.bind_address,
                 "the Foxglove server's address; anything but the loopback requires --token")
      ->capture_default_str();
  cmd.add_option("--token", a.streams.server.token,
                 "secret a Foxglove client must pass as ?token= (at least 8 characters)");
  cmd.add_option("--foxglove-jpeg-quality", a.streams.bridge.jpeg_quality,
                 "JPEG quality of the live camera channel (an MCAP recording stores the frames "
                 "as PNG)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd.add_option("--foxglove-time-scale", a.streams.time_scale,
                 "with --foxglove-port: simulated seconds per real second at most (0: as fast "
                 "as it runs)")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  cmd.add_flag("--no-progress", a.no_progress, "no progress display on stderr");
}

// A real Pioneer: no simulator, no ground truth, real time (docs/real-robot.md).
Expected<void> RunOnRobot(const MissionArgs& a, const eval::MissionOptions& o,
                          const FloornavConfig& config, const GlobalOptions& globals) {
  eval::RobotMissionOptions r;
  r.device = o.robot.substr(5);
  r.baud = a.baud;
  r.max_outage_s = a.max_outage_s;
  r.camera_file = o.camera_file.value_or("");
  r.camera_device = a.camera_device;
  r.goal = o.goal;
  r.explore = o.explore;
  r.timeout_s = o.phase_timeout_s;
  r.record_dir = o.record_dir;
  if (r.device.empty()) return MakeError(ErrorCode::kUsage, "--robot p2os:DEVICE needs a device");
  if (r.camera_file.empty())
    return MakeError(ErrorCode::kUsage,
                     "--robot {} needs --camera FILE: calibrate the real camera first "
                     "(docs/real-robot.md)",
                     o.robot);
  if (!r.goal && !r.explore)
    return MakeError(ErrorCode::kUsage, "--robot {} needs --goal x,y or --explore", o.robot);
  if (!o.reference_map.empty())
    return MakeError(ErrorCode::kUsage,
                     "--map works with the simulated robots (sim, p2os-sim); a real robot's "
                     "mission starts in its own frame");
  auto run = eval::RunRobotMission(r, MakeRunConfig(config), !a.no_progress && !globals.json);
  if (!run) return tl::unexpected(run.error());
  if (auto ok = WriteRobotMissionFiles(a.out_dir, *run); !ok) return ok;
  if (!run->outcome) return run->outcome;
  const eval::RobotMissionReport& report = run->report;
  if (globals.json) {
    std::fputs((JsonText(eval::ToJson(report), 2) + "\n").c_str(), stdout);
  } else {
    std::printf("robot %s: %s after %.0f s, %.1f m driven; wrote %s/\n", report.robot_name.c_str(),
                report.reached ? "goal reached" : "stopped", report.time_s, report.distance_m,
                a.out_dir.c_str());
  }
  return {};
}

// The simulated run's Foxglove outputs (--mcap, --foxglove-port): the simulator's exact camera
// and sonar, and the recording header a replay needs (as --record writes it).
Expected<std::unique_ptr<foxglove::RunStreams>> OpenStreams(const MissionArgs& a,
                                                            const eval::MissionOptions& o,
                                                            const eval::RunConfig& run) {
  const sim::SimCameraOptions& cam = run.sim.camera;
  robot::RecordingHeader header;
  header.source = o.robot == "p2os-sim" ? "sim (p2os-sim robot)" : "sim";
  header.world = o.world;
  header.camera = sim::TrueFloorCamera(cam);
  header.camera_options_yaml = config::DumpYaml(cam);
  header.sonar_poses = run.sim.sonar.poses.empty() ? sim::PioneerP3dxSonarPoses()  // the sim's
                                                   : run.sim.sonar.poses;
  header.sonar_max_range_m = run.sim.sonar.max_range_m;
  auto info = foxglove::MakeCameraInfo(header.camera, sim::CameraMatrix(cam.intrinsics));
  if (!info) return tl::unexpected(info.error());
  info->distortion = cam.distortion;
  foxglove::RunStreamsOptions options = a.streams;
  if (options.foxglove_port < 0) options.time_scale = 0;  // nobody watches: full speed
  auto streams = foxglove::RunStreams::Open(options, std::move(*info), std::move(header));
  if (!streams) {
    return tl::unexpected(
        Annotate(streams.error(), a.streams.mcap_path.empty() ? "--foxglove-port" : "--mcap"));
  }
  if ((*streams)->LivePort() >= 0) {
    std::fprintf(stderr, "floornav mission: Foxglove at %s\n", (*streams)->LiveUrl().c_str());
    std::fflush(stderr);
  }
  return streams;
}

// The hooks that feed the streams every cycle and drive to the goals Foxglove publishes (taken
// here, on the mission's thread, never on the server's).
eval::CycleHooks StreamHooks(foxglove::RunStreams& streams) {
  eval::CycleHooks hooks;
  hooks.next_goal = [&streams]() -> std::optional<Point2> {
    auto goal = streams.TakeGoal();
    if (!goal) return std::nullopt;
    spdlog::info("goal from Foxglove: ({:.2f}, {:.2f})", goal->x, goal->y);
    return goal->translation();
  };
  hooks.after_cycle = [&streams](eval::Rig& rig, const nav::SensorInputs& in,
                                 nav::VelocityCommand command) {
    streams.OnCycle({rig.nav(), in, command, rig.sim().TruePose(), rig.sim().CollisionCount(),
                     &rig.SonarLayout()});
  };
  return hooks;
}

// The streams' figures as report notes (the run is worth more than its recording: a recording
// that stopped early is said, not fatal).
void AddStreamNotes(const MissionArgs& a, foxglove::RunStreams& streams,
                    eval::MissionReport& report) {
  const auto finished = streams.Finish();
  const foxglove::RunStreamsStats s = streams.Stats();
  if (!a.streams.mcap_path.empty()) {
    report.notes.push_back(
        finished ? fmt::format("recorded {} frames in {}", s.frames_recorded, a.streams.mcap_path)
                 : "the MCAP recording failed: " + finished.error().ToString());
  }
  if (a.streams.foxglove_port >= 0) {
    report.notes.push_back(fmt::format(
        "Foxglove: {} frames encoded, {} merged, {} messages sent, {} dropped; {} goals received, "
        "{} applied",
        s.live.frames, s.live.frames_replaced, s.live.server.sent, s.live.server.dropped,
        s.goals_received, s.goals_applied));
  }
}

// The stop hook: the name of the signal StopSignals caught, once one did.
std::optional<std::string> SignalStop() {
  if (!StopSignals::Requested()) return std::nullopt;
  return StopSignals::Name(StopSignals::Signal());
}

Expected<void> RunInSimulator(const MissionArgs& a, const eval::MissionOptions& o,
                              const FloornavConfig& config, const GlobalOptions& globals) {
  if (o.robot != "sim" && o.robot != "p2os-sim")
    return MakeError(ErrorCode::kUsage, "--robot {}: expected sim, p2os-sim or p2os:DEVICE",
                     o.robot);
  const eval::RunConfig run_config = MakeRunConfig(config);
  std::unique_ptr<foxglove::RunStreams> streams;
  if (!a.streams.mcap_path.empty() || a.streams.foxglove_port >= 0) {
    auto opened = OpenStreams(a, o, run_config);
    if (!opened) return tl::unexpected(opened.error());
    streams = std::move(*opened);
  }
  // Ctrl-C or SIGTERM: the run ends at the next cycle and writes its files as at the end (the
  // MCAP file finished), then exits with StopSignals::ExitCode; a second one exits at once.
  const StopSignals stop;
  AutosaveWriter autosave(a.out_dir);
  eval::MissionHooks hooks;
  if (streams) hooks.cycle = StreamHooks(*streams);
  hooks.autosave = [&autosave](eval::MissionRun so_far) { autosave.Save(std::move(so_far)); };
  hooks.stop = SignalStop;
  auto run = eval::RunMission(o, run_config, !a.no_progress && !globals.json, std::move(hooks));
  autosave.Finish();  // no save after this: the final files follow
  if (!run) return tl::unexpected(run.error());
  if (!run->report.interrupted_by.empty())
    SetExitStatus(StopSignals::ExitCode(StopSignals::Signal()));
  if (streams) AddStreamNotes(a, *streams, run->report);
  if (auto ok = WriteMissionFiles(a.out_dir, *run); !ok) return ok;
  if (globals.json) {
    std::fputs((JsonText(eval::ToJson(run->report), 2) + "\n").c_str(), stdout);
  } else {
    std::fputs(eval::Summary(run->report).c_str(), stdout);
    std::printf("  wrote %s/{map.yaml,map.pgm,map.png,trajectory.csv,report.json}\n",
                a.out_dir.c_str());
  }
  return {};
}

FLOORNAV_COMMAND(mission, "mission",
                 "The whole system in the simulator: calibrate, go to a goal (or explore), get "
                 "kidnapped, relocalize, reach a second goal; writes map, trajectory and report") {
  auto args = std::make_shared<MissionArgs>();
  AddMissionFlags(cmd, *args);
  return [args](const GlobalOptions& globals) -> Expected<void> {
    // Bad goal flags are usage errors before any file is read.
    for (auto [text, flag] :
         {std::pair{&args->goal, "--goal"}, std::pair{&args->second_goal, "--second-goal"}})
      if (auto g = ParseGoalFlag(*text, flag); !g) return tl::unexpected(g.error());
    auto config = LoadFloornavConfig(globals);
    if (!config) return tl::unexpected(config.error());
    auto options = ApplyFlags(*args, config->mission);
    if (!options) return tl::unexpected(options.error());
    if (options->robot.starts_with("p2os:")) {
      if (!args->streams.mcap_path.empty() || args->streams.foxglove_port >= 0)
        return MakeError(ErrorCode::kUsage,
                         "--mcap and --foxglove-port run in the simulator only (a real robot "
                         "records with --record)");
      return RunOnRobot(*args, *options, *config, globals);
    }
    return RunInSimulator(*args, *options, *config, globals);
  };
}

}  // namespace
}  // namespace floornav::app
