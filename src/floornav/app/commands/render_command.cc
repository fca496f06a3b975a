#include <cstdio>
#include <memory>
#include <sstream>

#include "floornav/app/command.h"
#include "floornav/core/image_io.h"
#include "floornav/sim/camera_model.h"
#include "floornav/sim/renderer.h"
#include "floornav/sim/sim_cli.h"
#include "floornav/sim/world.h"

namespace floornav::app {
namespace {

struct RenderArgs {
  std::string world = "office";
  std::string pose;
  std::string out;
  std::string truth;
  std::string camera;
  double time_s = 0.0;
};

FLOORNAV_COMMAND(render, "render", "Render one simulated camera frame (and its ground truth)") {
  auto args = std::make_shared<RenderArgs>();
  cmd.add_option("--world", args->world, "office, a world YAML or a ROS map YAML");
  cmd.add_option("--pose", args->pose, "robot pose x,y,yaw (m, m, rad); default: world start");
  cmd.add_option("-o,--out", args->out, "output image (.png)")->required();
  cmd.add_option("--truth", args->truth,
                 "also write the label image (0 beyond, 1 floor, 2 obstacle)");
  cmd.add_option("--camera", args->camera, "simulated camera options YAML (docs/sim.md)");
  cmd.add_option("--time", args->time_s, "simulated time in seconds (people positions)");
  return [args](const GlobalOptions&) -> Expected<void> {
    auto world = sim::LoadWorld(args->world);
    if (!world) return tl::unexpected(world.error());
    sim::SimCameraOptions camera;
    if (!args->camera.empty()) {
      auto loaded = sim::LoadSimCameraOptions(args->camera);
      if (!loaded) return tl::unexpected(loaded.error());
      camera = *loaded;
    }
    Pose2 pose = world->start;
    if (!args->pose.empty()) {
      auto parsed = sim::ParsePose(args->pose);
      if (!parsed) return tl::unexpected(parsed.error());
      pose = *parsed;
    }
    const sim::Renderer renderer(*world, camera);
    const sim::RenderOutput frame = renderer.Render(pose, args->time_s);
    if (auto ok = WriteImageAtomic(args->out, frame.bgr); !ok) return ok;
    if (!args->truth.empty()) {
      if (auto ok = WriteImageAtomic(args->truth, sim::LabelsForDisplay(frame.labels)); !ok)
        return ok;
    }
    return {};
  };
}

}  // namespace
}  // namespace floornav::app
