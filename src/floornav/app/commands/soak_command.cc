// floornav soak [--missions N] [--seed S] [--first-mission K] [--world W]... [--goals N] [--out
// DIR] The long soak (eval/soak.h): many short missions in one process; writes DIR/soak.json and
// fails (exit 1) when a mission ended in an error or resident memory grew more than allowed.
// Progress goes to stderr, one line per mission.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/core/file_util.h"
#include "floornav/core/json_text.h"
#include "floornav/eval/soak.h"
#include "floornav/eval/splits.h"
#include "floornav/eval/studies/acceptance_study.h"

namespace floornav::app {
namespace {

struct SoakArgs {
  eval::SoakOptions options;
  std::string out_dir = "out/soak";
  std::string data_dir;
  bool no_progress = false;
};

// The process's resident set in MiB (/proc/self/statm: size, resident, ... in pages).
double ResidentMb() {
  std::ifstream statm("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  statm >> pages_total >> pages_resident;
  return static_cast<double>(pages_resident) * static_cast<double>(::sysconf(_SC_PAGESIZE)) /
         (1024.0 * 1024.0);
}

// Every world of the splits file (tune and validation), resolved to its file.
Expected<std::vector<std::string>> SplitWorlds(const std::string& data_dir) {
  auto splits = eval::LoadSplits(eval::DefaultSplitsPath());
  if (!splits) return tl::unexpected(splits.error());
  std::vector<std::string> names = splits->worlds.tune;
  names.insert(names.end(), splits->worlds.validation.begin(), splits->worlds.validation.end());
  std::vector<std::string> files;
  for (const auto& name : names) {
    auto file = eval::studies::ResolveWorld(data_dir, name);
    if (!file) return tl::unexpected(file.error());
    files.push_back(*file);
  }
  return files;
}

Expected<void> Run(SoakArgs args, const GlobalOptions& globals) {
  auto config = LoadFloornavConfig(globals);
  if (!config) return tl::unexpected(config.error());
  if (args.options.worlds.empty()) {
    std::string data = args.data_dir;
    if (data.empty()) {
      const char* env = std::getenv("FLOORNAV_SHARED_DATA");
      data = env ? env : "../shared/data";
    }
    auto worlds = SplitWorlds(data);
    if (!worlds) return tl::unexpected(worlds.error());
    args.options.worlds = *worlds;
  }
  if (auto ok = eval::Validate(args.options); !ok) return ok;
  if (auto ok = EnsureDirectory(args.out_dir); !ok) return ok;
  eval::SoakHooks hooks;
  hooks.resident_mb = ResidentMb;
  const int last = args.options.first_mission + args.options.missions - 1;
  if (!args.no_progress) {
    hooks.mission_done = [last](const eval::SoakMission& m) {
      std::fprintf(stderr, "soak: %d/%d %s seed %llu: %d/%d reached, %d collisions, %.1f MiB%s%s\n",
                   m.number, last, m.world.c_str(), static_cast<unsigned long long>(m.seed),
                   m.reached, m.goals, m.collisions, m.resident_mb, m.error.empty() ? "" : ": ",
                   m.error.c_str());
    };
  }
  auto report = eval::RunSoak(args.options, MakeRunConfig(*config), hooks);
  if (!report) return tl::unexpected(report.error());
  const std::string text = JsonText(eval::ToJson(*report), 2) + "\n";
  if (auto ok = WriteFileAtomic(args.out_dir + "/soak.json", text); !ok) return ok;
  std::fputs(globals.json ? text.c_str() : eval::Summary(*report).c_str(), stdout);
  if (!report->passed) {
    return MakeError(
        ErrorCode::kInternal,
        "soak failed: {} missions ended in an error, memory grew {:.1f}% (limit {:.0f}%)",
        report->errors, 100.0 * report->memory_growth, 100.0 * args.options.max_memory_growth);
  }
  return {};
}

FLOORNAV_COMMAND(soak, "soak",
                 "Run many short simulated missions in one process; fails on any mission error "
                 "or on resident memory growing after the warm-up") {
  auto args = std::make_shared<SoakArgs>();
  auto& o = args->options;
  cmd.add_option("--missions", o.missions, "missions to run")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--seed", o.seed, "chooses each mission's world and goals")->capture_default_str();
  cmd.add_option("--first-mission", o.first_mission,
                 "number of the first mission to run: a run from K repeats missions K, K+1, ... "
                 "of the soak with the same seed (to split a long soak over processes)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--world", o.worlds,
                 "worlds to draw from (repeatable; default: every world of eval/splits.yaml)");
  cmd.add_option("--data", args->data_dir,
                 "shared data folder (default: $FLOORNAV_SHARED_DATA or ../shared/data)");
  cmd.add_option("--goals", o.goals_per_mission, "random reachable goals per mission")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--goal-timeout", o.goal_timeout_s, "simulated seconds per goal")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--warmup", o.warmup_missions, "missions before the memory baseline")
      ->capture_default_str();
  cmd.add_option("--max-memory-growth", o.max_memory_growth,
                 "allowed growth of resident memory after the warm-up (fraction)")
      ->capture_default_str();
  cmd.add_option("--out", args->out_dir, "writes soak.json here")->capture_default_str();
  cmd.add_flag("--no-progress", args->no_progress, "no progress lines on stderr");
  return [args](const GlobalOptions& globals) { return Run(*args, globals); };
}

}  // namespace
}  // namespace floornav::app
