#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/app/mission.h"
#include "floornav/core/file_util.h"
#include "floornav/core/json_text.h"

namespace floornav::app {
namespace {

struct AcceptanceArgs {
  AcceptanceOptions options;
  std::vector<std::string> worlds;
  std::string data_dir;
  std::string out_dir = "out/acceptance";
  double min_reached = 0.95;
  bool no_progress = false;
};

// The office and three real building maps (SLAM maps of real buildings).
std::vector<std::string> DefaultWorlds(const std::string& data_dir) {
  return {"office", data_dir + "/maps/derived_intel/intel.yaml",
          data_dir + "/maps/derived_aces/aces.yaml",
          data_dir + "/maps/willow_garage/willow-full-0.05.yaml"};
}

FLOORNAV_COMMAND(acceptance, "acceptance",
                 "Drive to many random reachable goals on the office and real building maps; "
                 "fails unless enough are reached without any collision") {
  auto args = std::make_shared<AcceptanceArgs>();
  cmd.add_option("--world", args->worlds,
                 "worlds (repeatable; default: office + intel, aces, willow garage maps)");
  cmd.add_option("--data", args->data_dir,
                 "shared data folder (default: $FLOORNAV_SHARED_DATA or ../shared/data)");
  cmd.add_option("--goals", args->options.goals_per_world, "goals per world")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--seed", args->options.seed, "random goals")->capture_default_str();
  cmd.add_option("--goal-timeout", args->options.goal_timeout_s, "simulated seconds per goal")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--robot", args->options.robot, "sim or p2os-sim")->capture_default_str();
  cmd.add_option("--out", args->out_dir,
                 "writes acceptance.json and, per world, the final map with its trajectory "
                 "(map-WORLD.png) and every goal's true and estimated poses "
                 "(trajectory-WORLD.csv) here")
      ->capture_default_str();
  cmd.add_option("--min-reached", args->min_reached, "fraction of goals that must be reached")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd.add_flag("--keep-map", args->options.keep_map,
               "one run per world: map and pose estimate carry over from goal to goal (default: "
               "each goal starts with the true pose and an empty map)");
  cmd.add_flag("--no-progress", args->no_progress, "no progress display on stderr");
  return [args](const GlobalOptions& globals) -> Expected<void> {
    AcceptanceOptions o = args->options;
    std::string data = args->data_dir;
    if (data.empty()) {
      const char* env = std::getenv("FLOORNAV_SHARED_DATA");
      data = env ? env : "../shared/data";
    }
    o.worlds = args->worlds.empty() ? DefaultWorlds(data) : args->worlds;
    for (const auto& w : o.worlds) {
      if (w != "office" && !w.starts_with("builtin:") && !std::filesystem::exists(w))
        return MakeError(ErrorCode::kNotFound, "world {}: no such file (see --data)", w);
    }
    if (o.robot != "sim" && o.robot != "p2os-sim")
      return MakeError(ErrorCode::kUsage, "--robot {}: expected sim or p2os-sim", o.robot);
    o.show_progress = !args->no_progress && !globals.json;
    o.out_dir = args->out_dir;
    if (auto ok = EnsureDirectory(o.out_dir); !ok) return tl::unexpected(ok.error());
    auto config = LoadFloornavConfig(globals);
    if (!config) return tl::unexpected(config.error());
    auto report = RunAcceptance(o, *config);
    if (!report) return tl::unexpected(report.error());
    const std::string text = JsonText(ToJson(*report), 2) + "\n";
    if (auto ok = EnsureDirectory(args->out_dir); !ok) return tl::unexpected(ok.error());
    if (auto ok = WriteFileAtomic(args->out_dir + "/acceptance.json", text); !ok)
      return tl::unexpected(ok.error());
    std::fputs(globals.json ? text.c_str() : Summary(*report).c_str(), stdout);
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
