// Acceptance per world on the split's seeds (eval::RunAcceptance): the fraction of random
// reachable goals reached, collisions per goal, goals falsely called reached and the path
// ratio. The conditions are named in every row: in the reset mode each goal starts from the
// true pose, with a fresh map, and the simulator's exact camera; in the continuous mode one
// robot drives the whole run with its calibrated camera and one map and pose estimate.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/eval/run_config.h"
#include "floornav/eval/studies/measurement.h"

namespace floornav::eval::studies {

inline constexpr const char* kAcceptanceConditions =
    "true-pose starts, fresh map per goal, exact camera, default people (5 added in map worlds)";
inline constexpr const char* kContinuousConditions =
    "continuous: one run per world, pose given once, calibrated camera, no carrying, "
    "relocalization after a failed goal, default people (5 added in map worlds)";

struct AcceptanceStudyInputs {
  std::string data_dir;
  std::vector<std::string> worlds;  // "office" or folders under maps/ (their first *.yaml)
  int goals_per_world = 20;
  std::uint64_t seed = 1;
  bool continuous = false;
};

// The world's file: "office" as is, a map folder as the first map YAML in it (by name).
// kNotFound when the folder holds none.
Expected<std::string> ResolveWorld(const std::string& data_dir, const std::string& world);

Expected<std::vector<Measurement>> RunAcceptanceStudy(const AcceptanceStudyInputs& inputs,
                                                      const RunConfig& config,
                                                      const ProgressFn& progress = {});

}  // namespace floornav::eval::studies
