#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/app/mission_files.h"
#include "floornav/core/file_util.h"
#include "floornav/core/json_text.h"
#include "floornav/eval/acceptance.h"

namespace floornav::app {
namespace {

struct AcceptanceArgs {
  eval::AcceptanceOptions flags;  // the flags' values; applied over `acceptance:` when given
  std::vector<std::string> worlds;
  std::string data_dir;
  std::string out_dir = "out/acceptance";
  double min_reached = 0.95;
  bool no_progress = false;
  bool gyro = false;
  CLI::Option* goals = nullptr;
  CLI::Option* seed = nullptr;
  CLI::Option* goal_timeout = nullptr;
  CLI::Option* robot = nullptr;
  CLI::Option* keep_map = nullptr;
  CLI::Option* people = nullptr;
  CLI::Option* continuous = nullptr;
};

// The office and three real building maps (SLAM maps of real buildings).
std::vector<std::string> DefaultWorlds(const std::string& data_dir) {
  return {"office", data_dir + "/maps/derived_intel/intel.yaml",
          data_dir + "/maps/derived_aces/aces.yaml",
          data_dir + "/maps/willow_garage/willow-full-0.05.yaml"};
}

// The config's acceptance options with the given flags applied over them, the worlds checked.
Expected<eval::AcceptanceOptions> ApplyFlags(const AcceptanceArgs& a, eval::AcceptanceOptions o) {
  if (a.goals->count()) o.goals_per_world = a.flags.goals_per_world;
  if (a.seed->count()) o.seed = a.flags.seed;
  if (a.goal_timeout->count()) o.goal_timeout_s = a.flags.goal_timeout_s;
  if (a.robot->count()) o.robot = a.flags.robot;
  if (a.keep_map->count()) o.keep_map = true;
  if (a.people->count()) o.people = a.flags.people;
  if (a.continuous->count()) o.continuous = true;
  if (!a.worlds.empty()) o.worlds = a.worlds;
  if (o.worlds.empty()) {
    std::string data = a.data_dir;
    if (data.empty()) {
      const char* env = std::getenv("FLOORNAV_SHARED_DATA");
      data = env ? env : "../shared/data";
    }
    o.worlds = DefaultWorlds(data);
  }
  for (const auto& w : o.worlds) {
    if (w != "office" && !w.starts_with("builtin:") && !std::filesystem::exists(w))
      return MakeError(ErrorCode::kNotFound, "world {}: no such file (see --data)", w);
  }
  if (o.robot != "sim" && o.robot != "p2os-sim")
    return MakeError(ErrorCode::kUsage, "--robot {}: expected sim or p2os-sim", o.robot);
  return o;
}

void AddAcceptanceFlags(CLI::App& cmd, AcceptanceArgs& a) {
  cmd.add_option("--world", a.worlds,
                 "worlds (repeatable; default: office + intel, aces, willow garage maps)");
  cmd.add_option("--data", a.data_dir,
                 "shared data folder (default: $FLOORNAV_SHARED_DATA or ../shared/data)");
  a.goals = cmd.add_option("--goals", a.flags.goals_per_world, "goals per world")
                ->check(CLI::PositiveNumber)
                ->capture_default_str();
  a.seed = cmd.add_option("--seed", a.flags.seed, "random goals")->capture_default_str();
  a.goal_timeout =
      cmd.add_option("--goal-timeout", a.flags.goal_timeout_s, "simulated seconds per goal")
          ->check(CLI::PositiveNumber)
          ->capture_default_str();
  a.robot = cmd.add_option("--robot", a.flags.robot, "sim or p2os-sim")->capture_default_str();
  cmd.add_option("--out", a.out_dir,
                 "writes acceptance.json and, per world, the final map with its trajectory "
                 "(map-WORLD.png) and every goal's true and estimated poses "
                 "(trajectory-WORLD.csv) here")
      ->capture_default_str();
  cmd.add_option("--min-reached", a.min_reached, "fraction of goals that must be reached")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  a.keep_map = cmd.add_flag("--keep-map", a.flags.keep_map,
                            "one run per world: map and pose estimate carry over from goal to "
                            "goal (default: each goal starts with the true pose and an empty map)");
  a.continuous = cmd.add_flag(
      "--continuous", a.flags.continuous,
      "one robot, map and pose estimate per world for the whole run: the camera from its "
      "calibration, no true-pose starts, no carrying; after a failed goal the robot "
      "relocalizes against the map it built");
  a.people = cmd.add_option("--people", a.flags.people,
                            "people walking random loops through each world's free floor at "
                            "0.5-1.2 m/s (default -1: 5 in a ROS map world, none added elsewhere)")
                 ->check(CLI::Range(-1, 1000));
  cmd.add_flag("--gyro", a.gyro,
               "the simulated robot has a yaw-rate gyro (sim.gyro, a cheap MEMS one), fused with "
               "its odometry");
  cmd.add_flag("--no-progress", a.no_progress, "no progress display on stderr");
}

FLOORNAV_COMMAND(acceptance, "acceptance",
                 "Drive to many random reachable goals on the office and real building maps; "
                 "fails unless enough are reached without any collision") {
  auto args = std::make_shared<AcceptanceArgs>();
  AddAcceptanceFlags(cmd, *args);
  return [args](const GlobalOptions& globals) -> Expected<void> {
    auto config = LoadFloornavConfig(globals);
    if (!config) return tl::unexpected(config.error());
    auto o = ApplyFlags(*args, config->acceptance);
    if (!o) return tl::unexpected(o.error());
    if (auto ok = EnsureDirectory(args->out_dir); !ok) return ok;
    eval::RunConfig run = MakeRunConfig(*config);
    if (args->gyro) run.sim.gyro.enabled = true;
    auto report = eval::RunAcceptance(
        *o, run, !args->no_progress && !globals.json,
        args->out_dir.empty() ? eval::AcceptanceOutputs{} : AcceptanceFiles(args->out_dir));
    if (!report) return tl::unexpected(report.error());
    const std::string text = JsonText(eval::ToJson(*report), 2) + "\n";
    if (auto ok = WriteFileAtomic(args->out_dir + "/acceptance.json", text); !ok)
      return tl::unexpected(ok.error());
    std::fputs(globals.json ? text.c_str() : eval::Summary(*report).c_str(), stdout);
    if (report->reached_fraction < args->min_reached || report->total_collisions > 0)
      return MakeError(ErrorCode::kInternal,
                       "acceptance failed: {}/{} goals reached (need {:.0f}%), {} collisions",
                       report->total_reached, report->total_goals, 100.0 * args->min_reached,
                       report->total_collisions);
    return {};
  };
}

}  // namespace
}  // namespace floornav::app
