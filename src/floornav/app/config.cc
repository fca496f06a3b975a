#include "floornav/app/config.h"

#include "floornav/app/command.h"

namespace floornav::app {

const std::vector<DerivedKey>& RobotDerivedKeys() {
  static const std::vector<DerivedKey> keys = {
      {"planning.robot_width_m", "robot.footprint.half_width_m and robot.planning_clearance_m"},
      {"nav.robot_width_m", "robot.footprint.half_width_m and robot.planning_clearance_m"},
      {"nav.safety.robot_front_m", "robot.footprint.front_m"},
      {"nav.safety.robot_rear_m", "robot.footprint.rear_m"},
      {"nav.safety.robot_half_width_m", "robot.footprint.half_width_m"},
      {"mapping.sonar.beam_width_rad", "robot.sonar.beam_width_rad"},
      {"mapping.sonar.min_range_m", "robot.sonar.min_range_m"},
      {"mapping.sonar.max_range_m", "robot.sonar.max_range_m"},
      {"sim.drive.wheel_base_m", "robot.wheel_base_m"},
      {"sim.drive.wheel_radius_m", "robot.wheel_radius_m"},
      {"sim.drive.footprint_front_m", "robot.footprint.front_m"},
      {"sim.drive.footprint_rear_m", "robot.footprint.rear_m"},
      {"sim.drive.footprint_half_width_m", "robot.footprint.half_width_m"},
      {"sim.drive.body_height_m", "robot.body_height_m"},
      {"sim.sonar.poses", "robot.sonar.poses"},
      {"sim.sonar.beam_width_rad", "robot.sonar.beam_width_rad"},
      {"sim.sonar.min_range_m", "robot.sonar.min_range_m"},
      {"sim.sonar.max_range_m", "robot.sonar.max_range_m"},
      {"sim.camera.mount", "robot.camera_mount"},
  };
  return keys;
}

// The switches of vision::ResolveProfile: a named profile overwrites each of them.
const std::vector<std::string>& VisionProfileKeys() {
  static const std::vector<std::string> keys = {"downsample",
                                                "connect_to_reference",
                                                "column_gap_frac",
                                                "column_smooth_frac",
                                                "column_extend_px",
                                                "shadow_tolerance",
                                                "reflection_tolerance",
                                                "temporal_weight",
                                                "colour_model",
                                                "edge_moment",
                                                "network"};
  return keys;
}

void ApplyRobotModel(FloornavConfig& c) {
  const robot::RobotModel& r = c.robot;
  const double planning_width_m = robot::PlanningWidthM(r);
  c.planning.robot_width_m = planning_width_m;
  c.nav.robot_width_m = planning_width_m;
  c.nav.safety.robot_front_m = r.footprint.front_m;
  c.nav.safety.robot_rear_m = r.footprint.rear_m;
  c.nav.safety.robot_half_width_m = r.footprint.half_width_m;
  c.mapping.sonar.beam_width_rad = r.sonar.beam_width_rad;
  c.mapping.sonar.min_range_m = r.sonar.min_range_m;
  c.mapping.sonar.max_range_m = r.sonar.max_range_m;
  c.sim.drive.wheel_base_m = r.wheel_base_m;
  c.sim.drive.wheel_radius_m = r.wheel_radius_m;
  c.sim.drive.footprint_front_m = r.footprint.front_m;
  c.sim.drive.footprint_rear_m = r.footprint.rear_m;
  c.sim.drive.footprint_half_width_m = r.footprint.half_width_m;
  c.sim.drive.body_height_m = r.body_height_m;
  c.sim.sonar.poses = r.sonar.poses;
  c.sim.sonar.beam_width_rad = r.sonar.beam_width_rad;
  c.sim.sonar.min_range_m = r.sonar.min_range_m;
  c.sim.sonar.max_range_m = r.sonar.max_range_m;
  c.sim.camera.mount = r.camera_mount;
}

namespace {

// kConfig when the tree names a key the configuration does not take from the user.
Expected<void> RejectFixedKeys(const config::ConfigTree& tree) {
  for (const DerivedKey& d : RobotDerivedKeys()) {
    if (config::FindKey(tree.root, d.key).IsDefined()) {
      return MakeError(ErrorCode::kConfig,
                       "{}: {} comes from the robot model ({}); set that instead", tree.source,
                       d.key, d.from);
    }
  }
  const YAML::Node profile = config::FindKey(tree.root, "vision.profile");
  std::string name = vision::SegmentationOptions{}.profile;
  if (profile.IsDefined() && profile.IsScalar()) name = profile.Scalar();
  if (name == "custom") return {};
  for (const std::string& key : VisionProfileKeys()) {
    if (config::FindKey(tree.root, "vision." + key).IsDefined()) {
      return MakeError(ErrorCode::kConfig,
                       "{}: vision.{} is fixed by vision.profile '{}'; set vision.profile to "
                       "custom to choose it",
                       tree.source, key, name);
    }
  }
  return {};
}

}  // namespace

Expected<FloornavConfig> LoadFloornavConfig(const std::optional<std::string>& file,
                                            const std::vector<std::string>& sets) {
  auto tree = config::LoadConfigTree(file, sets);
  if (!tree) return tl::unexpected(tree.error());
  if (auto ok = RejectFixedKeys(*tree); !ok) return tl::unexpected(ok.error());
  auto loaded = config::DecodeYaml<FloornavConfig>(tree->root, tree->source);
  if (!loaded) return loaded;
  ApplyRobotModel(*loaded);
  return loaded;
}

Expected<FloornavConfig> LoadFloornavConfig(const GlobalOptions& globals) {
  return LoadFloornavConfig(globals.config_file, globals.sets);
}

std::string DumpFloornavConfig(const FloornavConfig& config) {
  YAML::Node tree = config::EncodeYaml(config);
  for (const DerivedKey& d : RobotDerivedKeys()) config::RemoveKey(tree, d.key);
  if (config.vision.profile != "custom") {
    for (const std::string& key : VisionProfileKeys()) config::RemoveKey(tree, "vision." + key);
  }
  return config::DumpYaml(tree);
}

eval::RunConfig MakeRunConfig(const FloornavConfig& config) {
  eval::RunConfig run;
  run.random_seed = config.random_seed;
  run.nav = nav::MakeNavigatorOptions(config.nav, config.vision, config.mapping, config.planning,
                                      config.localization);
  run.sim = config.sim;
  run.camera = config.camera;
  run.robot = config.robot;
  run.p2os = config.p2os;
  return run;
}

}  // namespace floornav::app
