// The whole of floornav's configuration: one section per module, each the module's own options
// struct. `floornav print-config` dumps it; `--config FILE` and `--set` load into it.
// To add a section: include the module's options header, add a field and one visit line.
#pragma once

#include <cstdint>

#include "floornav/camera/options.h"
#include "floornav/core/config.h"
#include "floornav/eval/acceptance_options.h"
#include "floornav/eval/mission_options.h"
#include "floornav/eval/run_config.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/mapping/mapping_options.h"
#include "floornav/nav/navigator.h"
#include "floornav/planning/planner.h"
#include "floornav/sim/simulator.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::app {

struct FloornavConfig {
  std::uint64_t random_seed = 1;  // every random process derives its seed from this
  mapping::MappingOptions mapping;
  planning::PlannerOptions planning;
  vision::SegmentationOptions vision;
  sim::SimulatorOptions sim;
  camera::CameraOptions camera;
  localization::LocalizerOptions localization;
  nav::NavigatorTuning nav;
  eval::MissionOptions mission;        // `floornav mission` (its flags override these)
  eval::AcceptanceOptions acceptance;  // `floornav acceptance` (its flags override these)
};

template <class V>
void VisitFields(FloornavConfig& c, V& v) {
  v("random_seed", c.random_seed);
  v("mapping", c.mapping);
  v("planning", c.planning);
  v("vision", c.vision);
  v("sim", c.sim);
  v("camera", c.camera);
  v("localization", c.localization);
  v("nav", c.nav);
  v("mission", c.mission);
  v("acceptance", c.acceptance);
}

// Defaults, then the --config file, then the --set overrides.
struct GlobalOptions;
Expected<FloornavConfig> LoadFloornavConfig(const GlobalOptions& globals);

// The modules' sections an evaluation run (mission, acceptance, calibration) takes.
eval::RunConfig MakeRunConfig(const FloornavConfig& config);

}  // namespace floornav::app
