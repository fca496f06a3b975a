#include "floornav/eval/studies/sim_calibration_study.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "floornav/eval/internal/report_json.h"
#include "floornav/eval/sim_calibration.h"
#include "floornav/eval/studies/acceptance_study.h"
#include "floornav/sim/world.h"

namespace floornav::eval::studies {
namespace {

// What the calibrations of one world (or of all) gave.
struct Outcomes {
  int runs = 0, succeeded = 0, within_limits = 0;
  std::vector<double> errors_m, alpha_errors_deg;  // of the successful ones

  void Add(const Outcomes& o) {
    runs += o.runs;
    succeeded += o.succeeded;
    within_limits += o.within_limits;
    errors_m.insert(errors_m.end(), o.errors_m.begin(), o.errors_m.end());
    alpha_errors_deg.insert(alpha_errors_deg.end(), o.alpha_errors_deg.begin(),
                            o.alpha_errors_deg.end());
  }
};

double Max(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

void Emit(const std::string& conditions, const Outcomes& o, std::vector<Measurement>& out) {
  const double n = o.runs > 0 ? o.runs : 1;
  const int ok = static_cast<int>(o.errors_m.size());
  out.push_back({"calibration", "simulated: succeeded", conditions, o.succeeded / n, o.runs});
  out.push_back({"calibration", "simulated: within the mission's limits (5 cm, 2 deg)", conditions,
                 o.within_limits / n, o.runs});
  out.push_back({"calibration", "simulated: median floor error (m)", conditions,
                 internal::Median(o.errors_m), ok});
  out.push_back(
      {"calibration", "simulated: worst floor error (m)", conditions, Max(o.errors_m), ok});
  out.push_back({"calibration", "simulated: median floor-frame heading error (deg)", conditions,
                 internal::Median(o.alpha_errors_deg), ok});
}

}  // namespace

Expected<std::vector<Measurement>> RunSimCalibrationStudy(const SimCalibrationStudyInputs& in,
                                                          const RunConfig& config,
                                                          const ProgressFn& progress) {
  std::vector<Measurement> out;
  Outcomes all;
  const std::uint64_t last_seed = in.first_seed + static_cast<std::uint64_t>(in.seeds) - 1;
  for (const auto& name : in.worlds) {
    auto file = ResolveWorld(in.data_dir, name);
    if (!file) return tl::unexpected(file.error());
    auto world = sim::LoadWorld(*file);
    if (!world) return tl::unexpected(Annotate(world.error(), name));
    if (progress)
      progress(
          fmt::format("calibration (simulator): {}, seeds {}-{}", name, in.first_seed, last_seed));
    Outcomes here;
    for (std::uint64_t seed = in.first_seed; seed <= last_seed; ++seed) {
      sim::SimulatorOptions sim_options = config.sim;
      sim_options.seed = seed;
      sim_options.camera.seed = seed;
      ++here.runs;
      auto result = CalibrateInSimulator(*world, sim_options, config.camera, {});
      if (!result) continue;  // no view of the square, no fit: a failed calibration
      ++here.succeeded;
      const TruthCheck& t = result->truth;
      here.errors_m.push_back(t.median_error_m);
      here.alpha_errors_deg.push_back(std::abs(t.alpha_error_deg));
      here.within_limits += t.median_error_m <= in.max_error_m &&
                            std::abs(t.alpha_error_deg) <= in.max_alpha_error_deg;
    }
    Emit(fmt::format("{}, seeds {}-{}, the 0.21 m square, against the exact camera", name,
                     in.first_seed, last_seed),
         here, out);
    all.Add(here);
  }
  // The same conditions on every split, so that the tune and validation figures pair up.
  Emit(fmt::format("the split's worlds, {} seeds each, the 0.21 m square, against the exact camera",
                   in.seeds),
       all, out);
  return out;
}

}  // namespace floornav::eval::studies
