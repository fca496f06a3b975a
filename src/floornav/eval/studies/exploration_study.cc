#include "floornav/eval/studies/exploration_study.h"

#include <fmt/format.h>

#include <map>

#include "floornav/eval/coverage.h"
#include "floornav/eval/ground_truth.h"
#include "floornav/eval/mission.h"
#include "floornav/eval/studies/acceptance_study.h"
#include "floornav/sim/world.h"

namespace floornav::eval::studies {
namespace {

constexpr double kLimitSPer500M2 = 900.0;
constexpr double kOfficeLimitS = 600.0;

std::string CameraCondition(const std::string& camera_source) {
  return camera_source.rfind("exact", 0) == 0 ? "exact camera (the simulated calibration failed)"
                                              : "calibrated camera";
}

// The figures over several explorations of one strategy.
struct Totals {
  int runs = 0, collisions = 0, reached_90 = 0;
  double coverage = 0.0, precision = 0.0, precision_03 = 0.0, driven_m = 0.0, mapped_m2 = 0.0;
};

}  // namespace

Expected<double> ReachableAreaM2(const std::string& world_file, const RunConfig& config) {
  auto world = sim::LoadWorld(world_file);
  if (!world) return tl::unexpected(world.error());
  auto truth = GroundTruth::Make(*world, config.nav, config.nav.mapping.grid.resolution_m);
  if (!truth) return tl::unexpected(Annotate(truth.error(), "true map"));
  return ReachableFloor(*truth, world->start.translation(), config.nav.robot_width_m / 2).area_m2();
}

double ExplorationLimitS(const std::string& world, double reachable_m2) {
  return world == "office" ? kOfficeLimitS : kLimitSPer500M2 * reachable_m2 / 500.0;
}

Expected<std::vector<Measurement>> RunExplorationStudy(const ExplorationStudyInputs& in,
                                                       const RunConfig& config,
                                                       const ProgressFn& progress) {
  std::vector<Measurement> out;
  std::map<std::string, Totals> totals;  // by strategy
  for (const auto& world : in.worlds) {
    auto file = ResolveWorld(in.data_dir, world);
    if (!file) return tl::unexpected(file.error());
    auto area = ReachableAreaM2(*file, config);
    if (!area) return tl::unexpected(Annotate(area.error(), world));
    const double limit_s = in.limit_scale * ExplorationLimitS(world, *area);
    for (const auto& strategy : in.strategies) {
      if (progress)
        progress(
            fmt::format("exploration: {} ({:.0f} m² reachable), strategy {}, {:.0f} s, seed {}",
                        world, *area, strategy, limit_s, in.seed));
      MissionOptions options;
      options.world = *file;
      options.explore = true;
      options.kidnap = false;
      options.phase_timeout_s = limit_s;
      options.autosave_period_s = 0.0;
      options.seed = in.seed;
      options.exact_camera_fallback = true;  // named in the conditions
      RunConfig run_config = config;
      run_config.nav.explore.strategy = strategy;
      auto run = RunMission(options, run_config, /*show_progress=*/false);
      if (!run) return tl::unexpected(Annotate(run.error(), world + ", strategy " + strategy));
      if (!run->report.exploration)
        return MakeError(ErrorCode::kInternal, "{}: the mission reported no exploration", world);
      const ExplorationReport& e = *run->report.exploration;
      const int collisions = run->report.total_collisions;
      const std::string c =
          fmt::format("{}, seed {}, strategy {}, {:.0f} s limit, {}, estimated pose", world,
                      in.seed, strategy, limit_s, CameraCondition(run->report.camera_source));
      out.push_back({"exploration", "reachable floor mapped", c, e.coverage, 1});
      out.push_back({"exploration", "time to 90 % (s; the limit when not reached)", c,
                     e.time_to_90_s.value_or(limit_s), 1});
      out.push_back(
          {"exploration", "driven per m² mapped (m)", c, e.distance_per_m2.value_or(0.0), 1});
      out.push_back({"exploration", "collisions", c, static_cast<double>(collisions), 1});
      out.push_back({"exploration", "obstacle precision (0.1 m)", c, e.obstacle_precision, 1});
      out.push_back({"exploration", "obstacle precision (0.3 m)", c, e.obstacle_precision_03, 1});
      Totals& t = totals[strategy];
      ++t.runs;
      t.collisions += collisions;
      t.reached_90 += e.time_to_90_s.has_value();
      t.coverage += e.coverage;
      t.precision += e.obstacle_precision;
      t.precision_03 += e.obstacle_precision_03;
      t.driven_m += e.distance_m;
      t.mapped_m2 += e.mapped_m2;
    }
  }
  // The same conditions on every split, so that the tune and validation figures pair up.
  for (const auto& strategy : in.strategies) {
    const Totals& t = totals[strategy];
    if (t.runs == 0) continue;
    const std::string c = fmt::format(
        "the split's worlds, its first seed, strategy {}, limit {}15 min per 500 m² reachable "
        "(office 10 min)",
        strategy, in.limit_scale == 1.0 ? "" : fmt::format("{:g} x ", in.limit_scale));
    const double n = t.runs;
    out.push_back({"exploration", "mean reachable floor mapped", c, t.coverage / n, t.runs});
    out.push_back(
        {"exploration", "worlds mapped to 90 % within the limit", c, t.reached_90 / n, t.runs});
    out.push_back({"exploration", "driven per m² mapped (m)", c,
                   t.mapped_m2 > 0 ? t.driven_m / t.mapped_m2 : 0.0, t.runs});
    out.push_back({"exploration", "collisions per world", c, t.collisions / n, t.runs});
    out.push_back({"exploration", "mean obstacle precision (0.1 m)", c, t.precision / n, t.runs});
    out.push_back(
        {"exploration", "mean obstacle precision (0.3 m)", c, t.precision_03 / n, t.runs});
  }
  return out;
}

}  // namespace floornav::eval::studies
