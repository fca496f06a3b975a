// Floor segmentation on the frames the robot's own camera renders in the simulator: random
// free poses in each world of a split (the world's people and the acceptance run's crowd in
// it), the renderer's labels as the truth (obstacles, people and space beyond the map are not
// floor). Mean floor IoU, precision and recall per profile over the split's worlds, over all
// pixels and over the bottom third; per world, the IoU and the bottom third's precision.
// These are the navigator's frames, not the randomized training frames of
// floornav_sim_frames (docs/vision.md has both).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/eval/run_config.h"
#include "floornav/eval/studies/measurement.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::eval::studies {

struct SimVisionStudyInputs {
  std::string data_dir;
  std::vector<std::string> worlds;  // as AcceptanceStudyInputs::worlds
  std::uint64_t seed = 1;           // the poses' draw (world number i draws seed * 7919 + i)
  int frames_per_world = 100;
  std::vector<std::string> profiles;  // empty: paper, default and learned
  vision::SegmentationOptions base;   // numeric parameters; the profile is set per run
};

// Errors: a world that cannot be loaded, a world with too little free floor to find the
// frames in (fewer than frames_per_world after 200 draws a frame), an unknown profile or a
// segmenter error (a missing model for `learned`).
Expected<std::vector<Measurement>> RunSimVisionStudy(const SimVisionStudyInputs& inputs,
                                                     const RunConfig& config,
                                                     const ProgressFn& progress = {});

}  // namespace floornav::eval::studies
