// The long soak (`floornav soak`, `make soak`): many short missions in one process, each in a
// world and with goals drawn from the seed, to find what only shows over hours: crashes, errors
// that should not happen, and memory that grows mission after mission.
//
// Each mission is one acceptance run (RunAcceptance) in one world with a few random reachable
// goals. Resident memory is sampled after every mission through an injected probe (the
// algorithm does no I/O); growth is measured from the end of the warm-up to the end.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/eval/run_config.h"

namespace floornav::eval {

struct SoakOptions {
  int missions = 1000;
  std::uint64_t seed = 1;  // chooses each mission's world and its goals' seed
  // The number of this run's first mission (1-based): a run from k repeats missions k,
  // k+1, ... of the soak with the same seed, so a long soak can be split over processes.
  int first_mission = 1;
  // Worlds to draw from ("office", world YAMLs, ROS map YAMLs); must not be empty.
  std::vector<std::string> worlds;
  int goals_per_mission = 2;
  double goal_timeout_s = 120.0;  // simulated seconds per goal
  // Missions before the memory baseline is taken (caches, allocator arenas and lazily built
  // tables settle first). The baseline also waits until every world the run drew has run once
  // (BaselineIndex).
  int warmup_missions = 10;
  double max_memory_growth = 0.10;  // fraction of the baseline allowed by the end
};

template <class V>
void VisitFields(SoakOptions& o, V& v) {
  v("missions", o.missions);
  v("seed", o.seed);
  v("first_mission", o.first_mission);
  v("worlds", o.worlds);
  v("goals_per_mission", o.goals_per_mission);
  v("goal_timeout_s", o.goal_timeout_s);
  v("warmup_missions", o.warmup_missions);
  v("max_memory_growth", o.max_memory_growth);
}

// kConfig naming the field: at least one mission and one world, first_mission >= 1, goals >= 1, a
// positive timeout, warm-up in 0..missions-1, growth >= 0.
Expected<void> Validate(const SoakOptions& o);

struct SoakMission {
  int number = 0;  // 1-based, in the whole soak (first_mission for a run's first)
  std::string world;
  std::uint64_t seed = 0;
  int goals = 0;
  int reached = 0;
  int collisions = 0;
  std::string error;  // the mission's error; empty when it ran
  double resident_mb = 0.0;
};

struct SoakReport {
  std::vector<SoakMission> missions;
  int goals = 0;
  int reached = 0;
  int collisions = 0;
  int errors = 0;
  int baseline_mission = 0;           // the mission after which the baseline was taken
  double baseline_resident_mb = 0.0;  // after the warm-up and every world once
  double final_resident_mb = 0.0;
  double peak_resident_mb = 0.0;
  double memory_growth = 0.0;  // (final - baseline) / baseline
  // No mission ended in an error and memory grew at most max_memory_growth. Goals missed and
  // collisions are reported, not judged: that is acceptance's job.
  bool passed = false;
};

struct SoakHooks {
  std::function<double()> resident_mb;                   // required: the process's RSS in MiB
  std::function<void(const SoakMission&)> mission_done;  // optional: progress
};

// The index in `missions` after which memory is the baseline: the warm-up's last mission, or
// later the first run of the last world to appear. Resident memory rises to what a process's
// largest world needs and falls back only in part, so a baseline taken before that world first
// ran would count its first run as growth. 0 for an empty list.
std::size_t BaselineIndex(const std::vector<SoakMission>& missions, int warmup_missions);

// Runs the soak. Errors: invalid options (kConfig), no memory probe (kInvalidArgument). A
// mission's own error is recorded in its row and the soak goes on.
Expected<SoakReport> RunSoak(const SoakOptions& options, const RunConfig& config,
                             const SoakHooks& hooks);

nlohmann::json ToJson(const SoakReport& report);
// A few lines for people: totals, memory, the first errors.
std::string Summary(const SoakReport& report);

}  // namespace floornav::eval
