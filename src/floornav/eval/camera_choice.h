// The camera model a simulated mission's navigator uses (phase 1 of the mission).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "floornav/camera/floor_camera.h"
#include "floornav/camera/options.h"
#include "floornav/core/error.h"
#include "floornav/sim/simulator.h"
#include "floornav/sim/world.h"

namespace floornav::eval {

// What the choice says about itself, for the mission's report.
struct CameraChoiceReport {
  std::string source;          // "sim calibration", "camera file PATH" or the fallback
  nlohmann::json calibration;  // the calibration's residuals and its check against the truth
  std::vector<std::string> notes;
};

struct CameraChoiceLimits {
  // A simulated calibration worse than this against the true camera is reported as such.
  double max_error_m = 0.05;
  double max_alpha_error_deg = 2.0;
  // When the procedure fails or misses the limits: true, the exact simulated camera is used
  // instead (said in the report); false, a failure is an error and a calibration outside the
  // limits is used as it is, with its error in the report (a real robot has nothing else).
  bool exact_fallback = true;
};

// A camera file when given (kNotFound, kParse from loading it); else the calibration procedure
// in the simulator (CalibrateInSimulator): within the limits its camera; otherwise as
// CameraChoiceLimits::exact_fallback says (the failed procedure's error when there is no
// fallback).
Expected<camera::FloorCamera> ChooseCamera(const std::optional<std::string>& camera_file,
                                           const CameraChoiceLimits& limits,
                                           const sim::World& world,
                                           const sim::SimulatorOptions& sim_options,
                                           const camera::CameraOptions& camera_options,
                                           CameraChoiceReport& report);

}  // namespace floornav::eval
