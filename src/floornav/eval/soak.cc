#include "floornav/eval/soak.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "floornav/eval/acceptance.h"

namespace floornav::eval {
namespace {

// The acceptance run that is mission `number` (1-based) of the soak: its world and seed come
// from one generator seeded with the soak's seed, so mission k is the same in every soak.
AcceptanceOptions MissionOptionsFor(const SoakOptions& o, std::mt19937_64& rng) {
  AcceptanceOptions a;
  a.worlds = {o.worlds[rng() % o.worlds.size()]};
  a.seed = rng();
  a.goals_per_world = o.goals_per_mission;
  a.goal_timeout_s = o.goal_timeout_s;
  return a;
}

void AddMission(SoakReport& r, const SoakMission& m) {
  r.missions.push_back(m);
  r.goals += m.goals;
  r.reached += m.reached;
  r.collisions += m.collisions;
  if (!m.error.empty()) ++r.errors;
  r.peak_resident_mb = std::max(r.peak_resident_mb, m.resident_mb);
}

}  // namespace

Expected<void> Validate(const SoakOptions& o) {
  if (o.missions < 1)
    return MakeError(ErrorCode::kConfig, "missions must be at least 1, got {}", o.missions);
  if (o.first_mission < 1) {
    return MakeError(ErrorCode::kConfig, "first_mission must be at least 1, got {}",
                     o.first_mission);
  }
  if (o.missions > std::numeric_limits<int>::max() - o.first_mission) {
    return MakeError(ErrorCode::kConfig, "first_mission + missions must be below {}, got {} + {}",
                     std::numeric_limits<int>::max(), o.first_mission, o.missions);
  }
  if (o.worlds.empty()) return MakeError(ErrorCode::kConfig, "worlds must not be empty");
  if (o.goals_per_mission < 1) {
    return MakeError(ErrorCode::kConfig, "goals_per_mission must be at least 1, got {}",
                     o.goals_per_mission);
  }
  if (!(o.goal_timeout_s > 0) || !std::isfinite(o.goal_timeout_s)) {
    return MakeError(ErrorCode::kConfig, "goal_timeout_s must be positive, got {}",
                     o.goal_timeout_s);
  }
  if (o.warmup_missions < 0 || o.warmup_missions >= o.missions) {
    return MakeError(ErrorCode::kConfig, "warmup_missions must be in 0..missions-1 ({}), got {}",
                     o.missions - 1, o.warmup_missions);
  }
  if (!(o.max_memory_growth >= 0) || !std::isfinite(o.max_memory_growth)) {
    return MakeError(ErrorCode::kConfig, "max_memory_growth must not be negative, got {}",
                     o.max_memory_growth);
  }
  return {};
}

std::size_t BaselineIndex(const std::vector<SoakMission>& missions, int warmup_missions) {
  std::size_t index = warmup_missions > 0 ? static_cast<std::size_t>(warmup_missions) - 1 : 0;
  std::set<std::string> seen;
  for (std::size_t i = 0; i < missions.size(); ++i) {
    if (seen.insert(missions[i].world).second) index = std::max(index, i);
  }
  return missions.empty() ? 0 : std::min(index, missions.size() - 1);
}

Expected<SoakReport> RunSoak(const SoakOptions& options, const RunConfig& config,
                             const SoakHooks& hooks) {
  if (auto ok = Validate(options); !ok) return tl::unexpected(ok.error());
  if (!hooks.resident_mb)
    return MakeError(ErrorCode::kInvalidArgument, "the soak needs a resident-memory probe");
  SoakReport report;
  std::mt19937_64 rng(options.seed);
  for (int skipped = 1; skipped < options.first_mission; ++skipped) MissionOptionsFor(options, rng);
  for (int run_index = 1; run_index <= options.missions; ++run_index) {
    const AcceptanceOptions a = MissionOptionsFor(options, rng);
    SoakMission m;
    m.number = options.first_mission + run_index - 1;
    m.world = a.worlds.front();
    m.seed = a.seed;
    m.goals = a.goals_per_world;
    auto run = RunAcceptance(a, config, /*show_progress=*/false);
    if (run) {
      m.reached = run->total_reached;
      m.collisions = run->total_collisions;
    } else {
      m.error = run.error().ToString();
    }
    m.resident_mb = hooks.resident_mb();
    AddMission(report, m);
    if (hooks.mission_done) hooks.mission_done(m);
  }
  const std::size_t baseline = BaselineIndex(report.missions, options.warmup_missions);
  report.baseline_mission = report.missions[baseline].number;
  report.baseline_resident_mb = report.missions[baseline].resident_mb;
  report.final_resident_mb = report.missions.back().resident_mb;
  report.memory_growth =
      report.baseline_resident_mb > 0
          ? (report.final_resident_mb - report.baseline_resident_mb) / report.baseline_resident_mb
          : 0.0;
  report.passed = report.errors == 0 && report.memory_growth <= options.max_memory_growth;
  return report;
}

nlohmann::json ToJson(const SoakReport& r) {
  nlohmann::json missions = nlohmann::json::array();
  for (const auto& m : r.missions) {
    missions.push_back({{"number", m.number},
                        {"world", m.world},
                        {"seed", m.seed},
                        {"goals", m.goals},
                        {"reached", m.reached},
                        {"collisions", m.collisions},
                        {"error", m.error},
                        {"resident_mb", m.resident_mb}});
  }
  return {{"missions", r.missions.size()},
          {"goals", r.goals},
          {"reached", r.reached},
          {"collisions", r.collisions},
          {"errors", r.errors},
          {"baseline_mission", r.baseline_mission},
          {"baseline_resident_mb", r.baseline_resident_mb},
          {"final_resident_mb", r.final_resident_mb},
          {"peak_resident_mb", r.peak_resident_mb},
          {"memory_growth", r.memory_growth},
          {"passed", r.passed},
          {"runs", missions}};
}

std::string Summary(const SoakReport& r) {
  std::string out = fmt::format(
      "soak: {} missions, {}/{} goals reached, {} collisions, {} errors\n"
      "memory: {:.1f} MiB after mission {} (the warm-up and every world once), {:.1f} MiB at "
      "the end ({:+.1f}%), peak {:.1f} MiB\n",
      r.missions.size(), r.reached, r.goals, r.collisions, r.errors, r.baseline_resident_mb,
      r.baseline_mission, r.final_resident_mb, 100.0 * r.memory_growth, r.peak_resident_mb);
  int shown = 0;
  for (const auto& m : r.missions) {
    if (m.error.empty() || shown++ >= 5) continue;
    out += fmt::format("  mission {} ({}, seed {}): {}\n", m.number, m.world, m.seed, m.error);
  }
  out += r.passed ? "soak passed\n" : "soak FAILED\n";
  return out;
}

}  // namespace floornav::eval
