#include "floornav/eval/camera_choice.h"

#include <fmt/format.h>

#include <cmath>

#include "floornav/camera/camera_file.h"
#include "floornav/camera/procedure.h"
#include "floornav/eval/sim_calibration.h"

namespace floornav::eval {

namespace {

nlohmann::json CalibrationJson(const SimCalibrationResult& calibration) {
  return {{"method", "sim square"},
          {"views", calibration.images.size()},
          {"phase1", camera::Phase1Json(calibration.phase1)},
          {"phase2", camera::Phase2Json(calibration.phase2)},
          {"against_true_camera",
           {{"median_floor_error_m", calibration.truth.median_error_m},
            {"max_floor_error_m", calibration.truth.max_error_m},
            {"alpha_error_deg", calibration.truth.alpha_error_deg},
            {"dx_error_mm", calibration.truth.dx_error_mm},
            {"dy_error_mm", calibration.truth.dy_error_mm}}}};
}

// "(median floor error ... m, alpha error ... deg; limits ... m, ... deg)" of a calibration that
// missed its limits.
std::string MissedLimits(const TruthCheck& check, const CameraChoiceLimits& limits) {
  return fmt::format(
      "(median floor error {:.3f} m, alpha error {:.1f} deg; limits {:.3f} m, "
      "{:.1f} deg)",
      check.median_error_m, check.alpha_error_deg, limits.max_error_m, limits.max_alpha_error_deg);
}

}  // namespace

Expected<camera::FloorCamera> ChooseCamera(const std::optional<std::string>& camera_file,
                                           const CameraChoiceLimits& limits,
                                           const sim::World& world,
                                           const sim::SimulatorOptions& sim_options,
                                           const camera::CameraOptions& camera_options,
                                           CameraChoiceReport& report) {
  if (camera_file) {
    auto file = camera::LoadCameraFile(*camera_file, camera_options.file);
    if (!file) return tl::unexpected(file.error());
    report.source = "camera file " + *camera_file;
    if (!file->has_floor_to_base)
      report.notes.push_back("the camera file has no floor-to-robot calibration (phase 2)");
    return file->camera;
  }
  // The procedure runs in its own copy of the world with the square on the floor.
  auto calibration =
      CalibrateInSimulator(world, sim_options, camera_options, SimCalibrationOptions{});
  if (calibration) {
    report.source = "calibrated in the simulator with the 0.21 m square (phase 1 + 2)";
    report.calibration = CalibrationJson(*calibration);
    const auto& check = calibration->truth;
    if (check.median_error_m <= limits.max_error_m &&
        std::abs(check.alpha_error_deg) <= limits.max_alpha_error_deg)
      return calibration->file.camera;
    if (!limits.exact_fallback) {
      report.notes.push_back(
          "the simulated calibration misses its limits against the true camera " +
          MissedLimits(check, limits) +
          ": the mission uses it all the same (--exact-camera-fallback would "
          "use the exact camera)");
      return calibration->file.camera;
    }
    report.notes.push_back("the simulated calibration was rejected against the true camera " +
                           MissedLimits(check, limits) +
                           ": the mission used the exact simulated camera instead");
    report.calibration["used"] = false;
  } else if (!limits.exact_fallback) {
    return tl::unexpected(
        Annotate(calibration.error(),
                 "the calibration in the simulator failed (--exact-camera-fallback runs the "
                 "mission on the simulator's exact camera instead)"));
  } else {
    report.notes.push_back("calibration in the simulator failed (" + calibration.error().message +
                           "): the mission used the exact simulated camera instead");
    report.calibration = {{"method", "failed"}, {"error", calibration.error().message}};
  }
  report.source = "exact simulated camera (sim::TrueFloorCamera)";
  return sim::TrueFloorCamera(sim_options.camera);
}

}  // namespace floornav::eval
