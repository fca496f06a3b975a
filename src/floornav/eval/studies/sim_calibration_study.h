// The paper's calibration procedure in the simulator (eval::CalibrateInSimulator: the 0.21 m
// square on the floor, views from several odometry poses, phase 1 and 2) per world of the split
// and per seed of the simulator's noise (odometry and camera), against the simulator's exact
// camera: the share of calibrations that succeed, the share within the mission's limits (its
// fallback to the exact camera below them), and the median and worst floor error (points up to
// 3 m ahead) and heading error of the floor frame. The measurements are filed under study
// "calibration", metrics "simulated ...".
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/eval/run_config.h"
#include "floornav/eval/studies/measurement.h"

namespace floornav::eval::studies {

struct SimCalibrationStudyInputs {
  std::string data_dir;
  std::vector<std::string> worlds;  // as AcceptanceStudyInputs::worlds
  std::uint64_t first_seed = 1;     // sim.seed and sim.camera.seed of the first calibration
  int seeds = 10;
  // The mission's limits (MissionOptions::max_calibration_error_m, ..._alpha_error_deg).
  double max_error_m = 0.05;
  double max_alpha_error_deg = 2.0;
};

// Errors: a world that cannot be loaded.
Expected<std::vector<Measurement>> RunSimCalibrationStudy(const SimCalibrationStudyInputs& inputs,
                                                          const RunConfig& config,
                                                          const ProgressFn& progress = {});

}  // namespace floornav::eval::studies
