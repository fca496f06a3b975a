#include <cstdio>
#include <memory>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/core/image_io.h"
#include "floornav/core/progress.h"
#include "floornav/robot/recording.h"
#include "floornav/sim/sim_cli.h"
#include "floornav/sim/simulator.h"
#include "floornav/sim/world.h"

namespace floornav::app {
namespace {

struct RecordArgs {
  std::string world = "office";
  std::string path;
  std::string out;
  std::string camera;
  std::string start;
  int every = 1;
  double period_s = 0.1;
  double speed_mps = 0.4;
  bool no_labels = false;
};

FLOORNAV_COMMAND(record, "record",
                 "Drive the simulated robot along waypoints and write a recording folder") {
  auto args = std::make_shared<RecordArgs>();
  cmd.add_option("--world", args->world, "office, a world YAML or a ROS map YAML");
  cmd.add_option("--path", args->path, "waypoints \"x1,y1;x2,y2;...\" (world frame, m)")
      ->required();
  cmd.add_option("--out", args->out, "recording folder (created)")->required();
  cmd.add_option("--camera", args->camera, "simulated camera options YAML (overrides sim.camera)");
  cmd.add_option("--start", args->start, "start pose x,y,yaw (default: the world's start)");
  cmd.add_option("--every", args->every, "record every N-th control tick")
      ->check(CLI::Range(1, 1000));
  cmd.add_option("--period", args->period_s, "control period in seconds")
      ->check(CLI::Range(0.01, 1.0));
  cmd.add_option("--speed", args->speed_mps, "driving speed in m/s")->check(CLI::Range(0.01, 2.0));
  cmd.add_flag("--no-labels", args->no_labels, "do not write ground-truth label images");
  return [args](const GlobalOptions& globals) -> Expected<void> {
    auto config = LoadFloornavConfig(globals);
    if (!config) return tl::unexpected(config.error());
    sim::SimulatorOptions options = config->sim;
    if (!args->camera.empty()) {
      auto camera = sim::LoadSimCameraOptions(args->camera);
      if (!camera) return tl::unexpected(camera.error());
      options.camera = *camera;
    }
    sim::RosMapWorldOptions map_options;
    if (!args->start.empty()) {
      auto start = sim::ParsePose(args->start);
      if (!start) return tl::unexpected(start.error());
      map_options.start = *start;
      options.start = *start;
    }
    auto path = sim::ParsePath(args->path);
    if (!path) return tl::unexpected(path.error());
    auto world = sim::LoadWorld(args->world, map_options);
    if (!world) return tl::unexpected(world.error());
    if (auto ok = sim::Validate(options); !ok) return tl::unexpected(Annotate(ok.error(), "sim"));
    sim::Simulator simulator(*world, options);
    if (simulator.FootprintCollides(simulator.TruePose())) {
      return MakeError(ErrorCode::kStartBlocked, "the start pose ({}, {}) touches an obstacle",
                       simulator.TruePose().x, simulator.TruePose().y);
    }

    robot::RecordingHeader header;
    header.source = "sim";
    header.world = world->name;
    header.camera = simulator.TrueCamera();
    header.camera_options_yaml = config::DumpYaml(options.camera);
    for (const auto& t : simulator.SonarLayout()) header.sonar_poses.push_back(t.T_base_sonar);
    header.sonar_max_range_m = options.sonar.max_range_m;
    auto writer = robot::RecordingWriter::Create(args->out, header);
    if (!writer) return tl::unexpected(writer.error());

    int tick = 0, index = 0;
    Expected<void> status;
    auto record_frame = [&](sim::Simulator& s) -> bool {
      auto frame = s.Capture();
      auto odom = s.ReadOdometry();
      auto sonar = s.ReadSonar();
      if (!frame || !odom || !sonar) {
        status = MakeError(ErrorCode::kInternal, "simulator read failed");
        return false;
      }
      robot::RecordedFrame rec;
      rec.index = index;
      rec.time_s = s.TimeS();
      rec.true_pose = s.TruePose();
      rec.odom_pose = odom->T_odom_base;
      rec.sonar_ranges_m = sonar->ranges_m;
      rec.image = robot::RecordingWriter::FramePath(index);
      if (!args->no_labels) rec.labels = robot::RecordingWriter::LabelPath(index);
      rec.collisions = s.CollisionCount();
      if (auto ok = WriteImageAtomic(args->out + "/" + rec.image, frame->bgr); !ok) {
        status = ok;
        return false;
      }
      if (!args->no_labels) {
        if (auto ok = WriteImageAtomic(args->out + "/" + rec.labels,
                                       sim::LabelsForDisplay(s.LastRender().labels));
            !ok) {
          status = ok;
          return false;
        }
      }
      if (auto ok = writer->Append(rec); !ok) {
        status = ok;
        return false;
      }
      ++index;
      return true;
    };
    if (!record_frame(simulator)) return status;
    sim::WaypointDriveOptions drive;
    drive.linear_mps = args->speed_mps;
    drive.control_period_s = args->period_s;
    auto driven = sim::DriveWaypoints(simulator, *path, drive, [&](sim::Simulator& s) {
      ++tick;
      if (tick % args->every != 0) return true;
      return record_frame(s);
    });
    if (!status) return status;
    if (!driven) return tl::unexpected(driven.error());
    if (globals.json) {
      std::printf("{\"frames\": %d, \"time_s\": %.3f, \"collisions\": %d}\n", index,
                  simulator.TimeS(), simulator.CollisionCount());
    } else {
      std::printf("recorded %d frames, %.1f s simulated, %d collisions -> %s\n", index,
                  simulator.TimeS(), simulator.CollisionCount(), args->out.c_str());
    }
    return {};
  };
}

}  // namespace
}  // namespace floornav::app
