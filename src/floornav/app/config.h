// The whole of floornav's configuration: one section per module, each the module's own options
// struct. `floornav print-config` dumps it; `--config FILE` and `--set` load into it.
// To add a section: include the module's options header, add a field and one visit line.
//
// The `robot:` section is the one robot model (robot/robot_model.h). The module fields that
// repeat one of its facts (planning.robot_width_m, nav.safety.robot_front_m,
// sim.drive.wheel_base_m, sim.camera.mount, ...: RobotDerivedKeys()) are derived from it when
// the configuration loads; naming one of them in a file or a --set is an error, and
// print-config leaves them out. A key that is overridden or ignored is an error too: a
// vision switch a named vision.profile fixes (VisionProfileKeys()).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "floornav/camera/options.h"
#include "floornav/core/config.h"
#include "floornav/eval/acceptance_options.h"
#include "floornav/eval/mission_options.h"
#include "floornav/eval/run_config.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/mapping/mapping_options.h"
#include "floornav/nav/navigator_options.h"
#include "floornav/planning/planner.h"
#include "floornav/robot/p2os_robot.h"
#include "floornav/robot/robot_model.h"
#include "floornav/sim/simulator.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::app {

struct FloornavConfig {
  std::uint64_t random_seed = 1;  // every random process derives its seed from this
  robot::RobotModel robot;
  mapping::MappingOptions mapping;
  planning::PlannerOptions planning;
  vision::SegmentationOptions vision;
  sim::SimulatorOptions sim;
  camera::CameraOptions camera;
  localization::LocalizerOptions localization;
  nav::NavigatorTuning nav;
  eval::MissionOptions mission;        // `floornav mission` (its flags override these)
  eval::AcceptanceOptions acceptance;  // `floornav acceptance` (its flags override these)
  robot::P2osOptions p2os;  // the Pioneer's driver (`mission --robot p2os:`, `robot check`)
};

template <class V>
void VisitFields(FloornavConfig& c, V& v) {
  v("random_seed", c.random_seed);
  v("robot", c.robot);
  v("mapping", c.mapping);
  v("planning", c.planning);
  v("vision", c.vision);
  v("sim", c.sim);
  v("camera", c.camera);
  v("localization", c.localization);
  v("nav", c.nav);
  v("mission", c.mission);
  v("acceptance", c.acceptance);
  v("p2os", c.p2os);
}

// A module key whose value comes from the robot model, and the robot key it comes from.
struct DerivedKey {
  const char* key;   // "sim.drive.wheel_base_m"
  const char* from;  // "robot.wheel_base_m"
};
const std::vector<DerivedKey>& RobotDerivedKeys();
// The vision keys a named vision.profile fixes (only "custom" takes them from the config).
const std::vector<std::string>& VisionProfileKeys();

// Copies the robot model into every module field that repeats one of its facts (the keys of
// RobotDerivedKeys(); the planner's and the navigator's robot_width_m = PlanningWidthM).
void ApplyRobotModel(FloornavConfig& config);

// Defaults, then the --config file, then the --set overrides, then ApplyRobotModel. kConfig for
// an unknown key, a derived key or a key the vision profile fixes.
struct GlobalOptions;
Expected<FloornavConfig> LoadFloornavConfig(const GlobalOptions& globals);
Expected<FloornavConfig> LoadFloornavConfig(const std::optional<std::string>& file,
                                            const std::vector<std::string>& sets);
// The YAML that print-config writes: every key but the derived ones and those the vision
// profile fixes, so that it loads back (LoadFloornavConfig) to the same configuration.
std::string DumpFloornavConfig(const FloornavConfig& config);

// The modules' sections an evaluation run (mission, acceptance, calibration) takes.
eval::RunConfig MakeRunConfig(const FloornavConfig& config);

}  // namespace floornav::app
