#include <memory>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/core/image_io.h"
#include "floornav/sim/sim_cli.h"
#include "floornav/sim/world.h"
#include "floornav/sim/world_image.h"

namespace floornav::app {
namespace {

struct WorldImageArgs {
  std::string world = "office";
  std::string out;
  std::string pose;
  double pixels_per_m = 40.0;
  double time_s = 0.0;
  bool no_view = false;
};

FLOORNAV_COMMAND(world_image, "world-image",
                 "Draw a world from above with the robot, its camera view, goals and people") {
  auto args = std::make_shared<WorldImageArgs>();
  cmd.add_option("--world", args->world, "office, a world YAML or a ROS map YAML");
  cmd.add_option("-o,--out", args->out, "output image (.png)")->required();
  cmd.add_option("--pose", args->pose, "robot pose x,y,yaw (default: the world's start)");
  cmd.add_option("--pixels-per-m", args->pixels_per_m, "scale")->check(CLI::Range(1.0, 400.0));
  cmd.add_option("--time", args->time_s, "simulated time (people positions)");
  cmd.add_flag("--no-view", args->no_view, "do not draw the camera's floor view");
  return [args](const GlobalOptions& globals) -> Expected<void> {
    auto config = LoadFloornavConfig(globals);
    if (!config) return tl::unexpected(config.error());
    auto world = sim::LoadWorld(args->world);
    if (!world) return tl::unexpected(world.error());
    sim::WorldImageOptions options;
    options.footprint = config->robot.footprint;
    options.pixels_per_m = args->pixels_per_m;
    options.time_s = args->time_s;
    if (!args->pose.empty()) {
      auto pose = sim::ParsePose(args->pose);
      if (!pose) return tl::unexpected(pose.error());
      options.robot = *pose;
    }
    if (!args->no_view) options.camera = config->sim.camera;
    return WriteImageAtomic(args->out, sim::DrawWorld(*world, options));
  };
}

}  // namespace
}  // namespace floornav::app
