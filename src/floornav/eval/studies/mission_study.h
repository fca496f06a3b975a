// The whole mission (`floornav mission`, `make demo`'s job) per world on the split's seeds:
// calibrate in the simulator, drive to a first goal, survey, be carried to another place,
// relocalize there and drive to a second goal. In the office the goals are the demo's (room_se,
// then room_sw); elsewhere the mission draws them at random from the reachable floor. Measured
// against the simulator's truth per kidnapping spot (MissionOptions::kidnap_spot): "known", a
// place the built map knows (the demo's), and "random", any clear reachable place: the first
// goal reached, relocalized right (within 0.5 m), relocalized wrong (farther), not relocalized,
// the second goal reached, collisions, and the missions that fell back to the exact camera
// because the simulated calibration failed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/eval/run_config.h"
#include "floornav/eval/studies/measurement.h"

namespace floornav::eval::studies {

struct MissionStudyInputs {
  std::string data_dir;
  std::vector<std::string> worlds;  // as AcceptanceStudyInputs::worlds
  std::uint64_t first_seed = 1;
  int seeds = 5;  // first_seed, first_seed + 1, ...
  std::vector<std::string> kidnap_spots = {"known", "random"};
};

Expected<std::vector<Measurement>> RunMissionStudy(const MissionStudyInputs& inputs,
                                                   const RunConfig& config,
                                                   const ProgressFn& progress = {});

}  // namespace floornav::eval::studies
