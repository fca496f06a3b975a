#include "floornav/eval/studies/acceptance_study.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "floornav/eval/acceptance.h"

namespace floornav::eval::studies {
namespace {

// One row set over `goals` (the path ratio over the goals that have one).
void Emit(const std::string& world, const std::vector<GoalOutcome>& goals, std::uint64_t seed,
          bool seed_in_conditions, const char* conditions, std::vector<Measurement>& out) {
  int reached = 0, collisions = 0, with_ratio = 0, false_reached = 0;
  double ratio_sum = 0.0;
  for (const auto& g : goals) {
    reached += g.reached;
    collisions += g.collisions;
    false_reached += g.false_reached;
    if (g.path_ratio > 0) {
      ratio_sum += g.path_ratio;
      ++with_ratio;
    }
  }
  const std::string c = seed_in_conditions ? fmt::format("{}, seed {}, {}", world, seed, conditions)
                                           : fmt::format("{}, {}", world, conditions);
  const int n = static_cast<int>(goals.size());
  const double d = n > 0 ? n : 1;
  out.push_back({"acceptance", "goals reached", c, reached / d, n});
  out.push_back({"acceptance", "collisions per goal", c, collisions / d, n});
  out.push_back({"acceptance", "goals falsely called reached (> 0.5 m)", c, false_reached / d, n});
  out.push_back({"acceptance", "mean path ratio", c, with_ratio > 0 ? ratio_sum / with_ratio : 0.0,
                 with_ratio});
}

}  // namespace

Expected<std::string> ResolveWorld(const std::string& data_dir, const std::string& world) {
  if (world == "office") return world;
  const std::filesystem::path dir = std::filesystem::path(data_dir) / "maps" / world;
  std::vector<std::string> yamls;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".yaml") yamls.push_back(e.path().string());
  }
  if (yamls.empty())
    return MakeError(ErrorCode::kNotFound, "world {}: no map YAML in {}", world, dir.string());
  return *std::min_element(yamls.begin(), yamls.end());
}

Expected<std::vector<Measurement>> RunAcceptanceStudy(const AcceptanceStudyInputs& in,
                                                      const RunConfig& config,
                                                      const ProgressFn& progress) {
  std::vector<Measurement> out;
  std::vector<GoalOutcome> all;
  const char* conditions = in.continuous ? kContinuousConditions : kAcceptanceConditions;
  for (const auto& world : in.worlds) {
    auto file = ResolveWorld(in.data_dir, world);
    if (!file) return tl::unexpected(file.error());
    if (progress)
      progress(fmt::format("acceptance{}: {} x {} goals, seed {}",
                           in.continuous ? " (continuous)" : "", world, in.goals_per_world,
                           in.seed));
    AcceptanceOptions options;
    options.worlds = {*file};
    options.goals_per_world = in.goals_per_world;
    options.seed = in.seed;
    options.keep_map = false;
    options.continuous = in.continuous;
    auto report = RunAcceptance(options, config, /*show_progress=*/false);
    if (!report) return tl::unexpected(Annotate(report.error(), world));
    Emit(world, report->goals, in.seed, true, conditions, out);
    all.insert(all.end(), report->goals.begin(), report->goals.end());
  }
  // The same conditions on every split, so that the tune and validation figures pair up.
  Emit("the split's worlds, its first seed", all, in.seed, false, conditions, out);
  return out;
}

}  // namespace floornav::eval::studies
