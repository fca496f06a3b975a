// Acceptance per world on the split's seeds (eval::RunAcceptance in its reset mode): the
// fraction of random reachable goals reached, collisions per goal and the path ratio. The
// conditions are those of the reset mode and are named in every row: each goal starts from the
// true pose, with a fresh map, and the simulator's exact camera.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/eval/run_config.h"
#include "floornav/eval/studies/measurement.h"

namespace floornav::eval::studies {

inline constexpr const char* kAcceptanceConditions =
    "true-pose starts, fresh map per goal, exact camera";

struct AcceptanceStudyInputs {
  std::string data_dir;
  std::vector<std::string> worlds;  // "office" or folders under maps/ (their first *.yaml)
  int goals_per_world = 20;
  std::uint64_t seed = 1;
};

// The world's file: "office" as is, a map folder as the first map YAML in it (by name).
// kNotFound when the folder holds none.
Expected<std::string> ResolveWorld(const std::string& data_dir, const std::string& world);

Expected<std::vector<Measurement>> RunAcceptanceStudy(const AcceptanceStudyInputs& inputs,
                                                      const RunConfig& config,
                                                      const ProgressFn& progress = {});

}  // namespace floornav::eval::studies
