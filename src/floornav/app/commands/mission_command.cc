#include <algorithm>
#include <cctype>
#include <cstdio>
#include <memory>
#include <string>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/app/mission.h"
#include "floornav/core/json_text.h"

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

struct MissionArgs {
  MissionOptions options;
  std::string goal;
  std::string second_goal;
  bool no_kidnap = false;
  bool no_progress = false;
  std::string camera;
  std::string camera_device = "0";
  int baud = 9600;
};

FLOORNAV_COMMAND(mission, "mission",
                 "The whole system in the simulator: calibrate, go to a goal (or explore), get "
                 "kidnapped, relocalize, reach a second goal; writes map, trajectory and report") {
  auto args = std::make_shared<MissionArgs>();
  cmd.add_option("--world", args->options.world,
                 "office, a world YAML or a ROS map YAML used as the world")
      ->capture_default_str();
  auto* goal = cmd.add_option("--goal", args->goal,
                              "first goal: x,y in metres (world frame) or the name of one of the "
                              "world's goals (office: corridor_end, room_sw, room_se, ...)");
  auto* explore = cmd.add_flag("--explore", args->options.explore,
                               "explore (nav.explore.strategy) instead of going to a goal");
  goal->excludes(explore);
  cmd.add_option("--second-goal", args->second_goal,
                 "goal after the kidnapping: x,y or a world goal's name");
  cmd.add_option("--robot", args->options.robot,
                 "sim (the simulator directly) or p2os-sim (the simulator behind the P2OS "
                 "emulator and floornav's P2OS driver)")
      ->capture_default_str();
  cmd.add_option("--camera", args->camera,
                 "camera file: skip the calibration phase (required with --robot p2os:DEVICE)");
  cmd.add_option("--camera-device", args->camera_device,
                 "real robot: OpenCV capture (V4L2 index, /dev/videoN or a video file)")
      ->capture_default_str();
  cmd.add_option("--baud", args->baud, "real robot: serial baud rate")->capture_default_str();
  cmd.add_option("--out", args->options.out_dir, "output folder")->capture_default_str();
  cmd.add_option("--record", args->options.record_dir,
                 "also record the run in this folder: camera frames with odometry, sonar and "
                 "commands (docs/recording-format.md; `floornav replay` re-runs it)");
  cmd.add_option("--seed", args->options.seed, "random goals and kidnapping pose")
      ->capture_default_str();
  cmd.add_option("--timeout", args->options.phase_timeout_s, "simulated seconds per phase")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_flag("--no-kidnap", args->no_kidnap, "skip phase 3 (kidnapping and relocalization)");
  cmd.add_flag("--no-progress", args->no_progress, "no progress display on stderr");
  return [args](const GlobalOptions& globals) -> Expected<void> {
    MissionOptions o = args->options;
    // x,y, or a name looked up in the world (RunMission says when there is no such goal).
    if (IsGoalName(args->goal)) {
      o.goal_name = args->goal;
    } else if (!args->goal.empty()) {
      auto p = ParsePoint(args->goal, "--goal");
      if (!p) return tl::unexpected(p.error());
      o.goal = *p;
    }
    if (IsGoalName(args->second_goal)) {
      o.second_goal_name = args->second_goal;
    } else if (!args->second_goal.empty()) {
      auto p = ParsePoint(args->second_goal, "--second-goal");
      if (!p) return tl::unexpected(p.error());
      o.second_goal = *p;
    }
    if (o.robot.starts_with("p2os:")) {
      // A real Pioneer: no simulator, no ground truth, real time (docs/real-robot.md).
      RobotMissionOptions r;
      r.device = o.robot.substr(5);
      r.baud = args->baud;
      r.camera_file = args->camera;
      r.camera_device = args->camera_device;
      r.goal = o.goal;
      r.explore = o.explore;
      r.timeout_s = o.phase_timeout_s;
      r.out_dir = o.out_dir;
      r.record_dir = o.record_dir;
      r.show_progress = !args->no_progress && !globals.json;
      if (r.device.empty())
        return MakeError(ErrorCode::kUsage, "--robot p2os:DEVICE needs a device");
      if (r.camera_file.empty())
        return MakeError(ErrorCode::kUsage,
                         "--robot {} needs --camera FILE: calibrate the real camera first "
                         "(docs/real-robot.md)",
                         o.robot);
      if (!r.goal && !r.explore)
        return MakeError(ErrorCode::kUsage, "--robot {} needs --goal x,y or --explore", o.robot);
      auto config = LoadFloornavConfig(globals);
      if (!config) return tl::unexpected(config.error());
      auto report = RunRobotMission(r, *config);
      if (!report) return tl::unexpected(report.error());
      if (globals.json) {
        std::fputs((JsonText(ToJson(*report), 2) + "\n").c_str(), stdout);
      } else {
        std::printf("robot %s: %s after %.0f s, %.1f m driven; wrote %s/\n",
                    report->robot_name.c_str(), report->reached ? "goal reached" : "stopped",
                    report->time_s, report->distance_m, r.out_dir.c_str());
      }
      return {};
    }
    if (o.robot != "sim" && o.robot != "p2os-sim")
      return MakeError(ErrorCode::kUsage, "--robot {}: expected sim, p2os-sim or p2os:DEVICE",
                       o.robot);
    if (!args->camera.empty()) o.camera_file = args->camera;
    o.kidnap = !args->no_kidnap;
    o.show_progress = !args->no_progress && !globals.json;
    auto config = LoadFloornavConfig(globals);
    if (!config) return tl::unexpected(config.error());
    auto report = RunMission(o, *config);
    if (!report) return tl::unexpected(report.error());
    if (globals.json) {
      std::fputs((JsonText(ToJson(*report), 2) + "\n").c_str(), stdout);
    } else {
      std::fputs(Summary(*report).c_str(), stdout);
      std::printf("  wrote %s/{map.yaml,map.pgm,map.png,trajectory.csv,report.json}\n",
                  o.out_dir.c_str());
    }
    return {};
  };
}

}  // namespace
}  // namespace floornav::app
