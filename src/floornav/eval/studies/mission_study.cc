#include "floornav/eval/studies/mission_study.h"

#include <fmt/format.h>

#include <map>

#include "floornav/eval/mission.h"
#include "floornav/eval/phase.h"
#include "floornav/eval/studies/acceptance_study.h"

namespace floornav::eval::studies {
namespace {

// What one or more missions gave.
struct Tally {
  int missions = 0;
  int first_reached = 0;
  int kidnapped = 0;  // phase 3 ran (a spot was found)
  int relocalized_right = 0, relocalized_wrong = 0, not_relocalized = 0;
  int second_reached = 0;
  int collisions = 0;
  int exact_camera = 0;  // the simulated calibration failed and the exact camera was used

  void Add(const MissionReport& r) {
    ++missions;
    collisions += r.total_collisions;
    exact_camera += r.camera_source.rfind("exact", 0) == 0;
    for (const PhaseReport& p : r.phases) {
      if (p.name == "goto") first_reached += p.reached;
      if (p.name != "kidnapped") continue;
      ++kidnapped;
      second_reached += p.reached;
      if (!p.localization_error_m) {
        ++not_relocalized;
      } else if (*p.localization_error_m <= kReachedToleranceM) {
        ++relocalized_right;
      } else {
        ++relocalized_wrong;
      }
    }
  }
  void Add(const Tally& t) {
    missions += t.missions;
    first_reached += t.first_reached;
    kidnapped += t.kidnapped;
    relocalized_right += t.relocalized_right;
    relocalized_wrong += t.relocalized_wrong;
    not_relocalized += t.not_relocalized;
    second_reached += t.second_reached;
    collisions += t.collisions;
    exact_camera += t.exact_camera;
  }
};

void Emit(const std::string& conditions, const Tally& t, std::vector<Measurement>& out) {
  const auto share = [](int part, int whole) { return whole > 0 ? double(part) / whole : 0.0; };
  const auto add = [&](const char* metric, double value, int items) {
    out.push_back({"mission", metric, conditions, value, items});
  };
  add("first goal reached", share(t.first_reached, t.missions), t.missions);
  add("relocalized within 0.5 m (of the kidnappings)", share(t.relocalized_right, t.kidnapped),
      t.kidnapped);
  add("relocalized wrongly (> 0.5 m)", share(t.relocalized_wrong, t.kidnapped), t.kidnapped);
  add("not relocalized", share(t.not_relocalized, t.kidnapped), t.kidnapped);
  add("second goal reached (of the kidnappings)", share(t.second_reached, t.kidnapped),
      t.kidnapped);
  add("collisions per mission", share(t.collisions, t.missions), t.missions);
  add("missions on the exact camera (calibration failed)", share(t.exact_camera, t.missions),
      t.missions);
}

constexpr const char* kConditions =
    "calibrated camera (exact when the calibration fails), estimated pose, the world's people";

}  // namespace

Expected<std::vector<Measurement>> RunMissionStudy(const MissionStudyInputs& in,
                                                   const RunConfig& config,
                                                   const ProgressFn& progress) {
  std::vector<Measurement> out;
  std::map<std::string, Tally> totals;  // by kidnapping spot
  const std::uint64_t last_seed = in.first_seed + static_cast<std::uint64_t>(in.seeds) - 1;
  const std::string seeds = in.seeds == 1 ? fmt::format("seed {}", in.first_seed)
                                          : fmt::format("seeds {}-{}", in.first_seed, last_seed);
  for (const auto& world : in.worlds) {
    auto file = ResolveWorld(in.data_dir, world);
    if (!file) return tl::unexpected(file.error());
    for (const auto& spot : in.kidnap_spots) {
      if (progress) progress(fmt::format("mission: {}, kidnap spot {}, {}", world, spot, seeds));
      Tally tally;
      for (std::uint64_t seed = in.first_seed; seed <= last_seed; ++seed) {
        MissionOptions options;
        options.world = *file;
        if (world == "office") {  // the demo's goals
          options.goal_name = "room_se";
          options.second_goal_name = "room_sw";
        }
        options.kidnap_spot = spot;
        options.exact_camera_fallback = true;  // counted: "missions on the exact camera"
        options.seed = seed;
        options.autosave_period_s = 0.0;
        auto run = RunMission(options, config, /*show_progress=*/false);
        if (!run)
          return tl::unexpected(Annotate(run.error(), fmt::format("{}, seed {}", world, seed)));
        tally.Add(run->report);
      }
      Emit(fmt::format("{}, {}, kidnap spot {}, {}", world, seeds, spot, kConditions), tally, out);
      totals[spot].Add(tally);
    }
  }
  // The same conditions on every split, so that the tune and validation figures pair up.
  for (const auto& spot : in.kidnap_spots) {
    Emit(fmt::format("the split's worlds, its first {} seed(s) each, kidnap spot {}, {}", in.seeds,
                     spot, kConditions),
         totals[spot], out);
  }
  return out;
}

}  // namespace floornav::eval::studies
