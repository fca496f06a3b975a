// Exploration per world on the split (the targets of docs/mission.md, "Exploration"): the
// mission's `--explore --no-kidnap` from the world's start with each strategy, for a time limit
// set by the building's reachable floor (15 simulated minutes per 500 m², 10 minutes for the
// office), measured against the true map (eval::ReachableFloor): the coverage at the limit,
// the time to 90 % coverage, the distance driven per m² mapped, collisions and the built map's
// obstacle precision within 0.1 m and 0.3 m of a true obstacle. The navigator runs on its
// estimated pose with the camera the mission's calibration gave (the exact camera when the
// simulated calibration fails; the conditions say which).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/eval/run_config.h"
#include "floornav/eval/studies/measurement.h"

namespace floornav::eval::studies {

struct ExplorationStudyInputs {
  std::string data_dir;
  std::vector<std::string> worlds;                              // as AcceptanceStudyInputs::worlds
  std::vector<std::string> strategies = {"frontier", "paper"};  // nav.explore.strategy
  std::uint64_t seed = 1;
  // Scales every world's time limit (the quick suite's short runs); 1 = ExplorationLimitS.
  double limit_scale = 1.0;
};

// The floor the robot can reach from the world's start (eval::ReachableFloor, clearance of half
// the robot's width), as the mission's report measures it. Errors from loading the world.
Expected<double> ReachableAreaM2(const std::string& world_file, const RunConfig& config);

// The simulated seconds an exploration of `reachable_m2` gets: 900 s per 500 m², and 600 s for
// the built-in office whatever its size.
double ExplorationLimitS(const std::string& world, double reachable_m2);

Expected<std::vector<Measurement>> RunExplorationStudy(const ExplorationStudyInputs& inputs,
                                                       const RunConfig& config,
                                                       const ProgressFn& progress = {});

}  // namespace floornav::eval::studies
