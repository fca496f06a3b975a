#include <fmt/format.h>

#include <cstdio>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/core/image_io.h"
#include "floornav/core/progress.h"
#include "floornav/core/stop_signals.h"
#include "floornav/foxglove/bridge.h"
#include "floornav/robot/recording.h"
#include "floornav/sim/camera_model.h"
#include "floornav/sim/renderer.h"
#include "floornav/sim/sim_cli.h"
#include "floornav/sim/simulator.h"
#include "floornav/sim/world.h"

namespace floornav::app {
namespace {

struct RecordArgs {
  std::string world = "office";
  std::string path;
  std::string out;
  std::string mcap;
  std::string camera;
  std::string start;
  int every = 1;
  double period_s = 0.1;
  double speed_mps = 0.4;
  bool no_labels = false;
};

// The MCAP recording of `record --mcap` (docs/foxglove.md): the view channels (the camera, the
// ground-truth floor mask, the true pose as base_link and odometry as odom, the sonar, the
// driven path) and the raw inputs a replay reads.
class McapOutput {
 public:
  static Expected<McapOutput> Open(const std::string& path, const sim::Simulator& simulator,
                                   const robot::RecordingHeader& header) {
    const sim::SimCameraOptions& camera = simulator.options().camera;
    auto info =
        foxglove::MakeCameraInfo(simulator.TrueCamera(), sim::CameraMatrix(camera.intrinsics));
    if (!info) return tl::unexpected(info.error());
    info->distortion = camera.distortion;
    auto recorder = foxglove::McapRecorder::Open(path, {}, {}, std::move(*info),
                                                 simulator.SonarLayout(), /*with_inputs=*/true);
    if (!recorder) return tl::unexpected(recorder.error());
    if (auto ok = (*recorder)->RecordHeader(header); !ok) return tl::unexpected(ok.error());
    return McapOutput(std::move(*recorder));
  }

  // One recorded frame: `rec` its line, `labels` its label image as stored (may be empty).
  Expected<void> Add(const sim::Simulator& s, const robot::RecordedFrame& rec, const cv::Mat& bgr,
                     const robot::SonarScan& sonar, const cv::Mat& labels) {
    foxglove::RobotFrame view;
    view.time_s = rec.time_s;
    view.T_map_base = s.TruePose();
    view.T_map_odom = view.T_map_base * Inverse(rec.odom_pose);
    view.true_pose = view.T_map_base;
    view.camera = bgr;
    if (!labels.empty())
      cv::compare(s.LastRender().labels, cv::Scalar(sim::kLabelFloor), view.floor_mask, cv::CMP_EQ);
    view.sonar = sonar;
    driven_.push_back(view.T_map_base.translation());
    view.trajectory = driven_;
    view.mode = "record";
    view.status_text = fmt::format("frame {}", rec.index);
    if (auto ok = recorder_->Record(view); !ok) return ok;
    return recorder_->RecordInputs(rec, bgr, labels);
  }
  Expected<void> Finish() { return recorder_->Finish(); }

 private:
  explicit McapOutput(std::unique_ptr<foxglove::McapRecorder> recorder)
      : recorder_(std::move(recorder)) {}
  std::unique_ptr<foxglove::McapRecorder> recorder_;
  std::vector<Point2> driven_;
};

FLOORNAV_COMMAND(record, "record",
                 "Drive the simulated robot along waypoints and write a recording folder and/or "
                 "an MCAP file") {
  auto args = std::make_shared<RecordArgs>();
  cmd.add_option("--world", args->world, "office, a world YAML or a ROS map YAML");
  cmd.add_option("--path", args->path, "waypoints \"x1,y1;x2,y2;...\" (world frame, m)")
      ->required();
  cmd.add_option("--out", args->out, "recording folder (created)");
  cmd.add_option("--mcap", args->mcap,
                 "also (or instead) record to this MCAP file: Foxglove's channels and the raw "
                 "inputs `floornav replay` and `floornav map` read (docs/foxglove.md)");
  cmd.add_option("--camera", args->camera, "simulated camera options YAML (overrides sim.camera)");
  cmd.add_option("--start", args->start, "start pose x,y,yaw (default: the world's start)");
  cmd.add_option("--every", args->every, "record every N-th control tick")
      ->check(CLI::Range(1, 1000));
  cmd.add_option("--period", args->period_s, "control period in seconds")
      ->check(CLI::Range(0.01, 1.0));
  cmd.add_option("--speed", args->speed_mps, "driving speed in m/s")->check(CLI::Range(0.01, 2.0));
  cmd.add_flag("--no-labels", args->no_labels, "do not write ground-truth label images");
  return [args](const GlobalOptions& globals) -> Expected<void> {
    if (args->out.empty() && args->mcap.empty())
      return MakeError(ErrorCode::kUsage, "record needs --out DIR, --mcap FILE or both");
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
    std::optional<robot::RecordingWriter> writer;
    if (!args->out.empty()) {
      auto created = robot::RecordingWriter::Create(args->out, header);
      if (!created) return tl::unexpected(created.error());
      writer = std::move(*created);
    }
    std::optional<McapOutput> mcap;
    if (!args->mcap.empty()) {
      auto opened = McapOutput::Open(args->mcap, simulator, header);
      if (!opened) return tl::unexpected(Annotate(opened.error(), "--mcap"));
      mcap = std::move(*opened);
    }

    int tick = 0, index = 0;
    Expected<void> status;
    // The folder's images, then its line (a reader never sees a line before its images).
    auto WriteFrame = [&](const robot::RecordedFrame& rec, const cv::Mat& bgr,
                          const cv::Mat& labels) -> Expected<void> {
      if (!writer) return {};
      if (auto ok = WriteImageAtomic(args->out + "/" + rec.image, bgr); !ok) return ok;
      if (!labels.empty()) {
        if (auto ok = WriteImageAtomic(args->out + "/" + rec.labels, labels); !ok) return ok;
      }
      return writer->Append(rec);
    };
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
      const cv::Mat labels =
          args->no_labels ? cv::Mat() : sim::LabelsForDisplay(s.LastRender().labels);
      status = WriteFrame(rec, frame->bgr, labels);
      if (status && mcap) status = mcap->Add(s, rec, frame->bgr, *sonar, labels);
      if (!status) return false;
      ++index;
      return true;
    };
    // Ctrl-C or SIGTERM end the drive at the next tick; the recording is closed as at the end
    // (the MCAP file's summary written) and the exit status says which signal stopped it.
    const StopSignals stop;
    if (!record_frame(simulator)) return status;
    sim::WaypointDriveOptions drive;
    drive.linear_mps = args->speed_mps;
    drive.control_period_s = args->period_s;
    auto driven = sim::DriveWaypoints(simulator, *path, drive, [&](sim::Simulator& s) {
      if (StopSignals::Requested()) return false;
      ++tick;
      if (tick % args->every != 0) return true;
      return record_frame(s);
    });
    if (!status) return status;
    if (!driven) return tl::unexpected(driven.error());
    if (writer) {
      if (auto ok = writer->Close(); !ok) return ok;
    }
    if (mcap) {
      if (auto ok = mcap->Finish(); !ok) return tl::unexpected(Annotate(ok.error(), "--mcap"));
    }
    const std::string where = args->out.empty()    ? args->mcap
                              : args->mcap.empty() ? args->out
                                                   : args->out + " and " + args->mcap;
    const int signal = StopSignals::Signal();
    if (globals.json) {
      std::printf(
          "{\"frames\": %d, \"time_s\": %.3f, \"collisions\": %d%s}\n", index, simulator.TimeS(),
          simulator.CollisionCount(),
          signal ? fmt::format(", \"interrupted_by\": \"{}\"", StopSignals::Name(signal)).c_str()
                 : "");
    } else {
      std::printf("recorded %d frames, %.1f s simulated, %d collisions -> %s%s\n", index,
                  simulator.TimeS(), simulator.CollisionCount(), where.c_str(),
                  signal ? (" (stopped by " + StopSignals::Name(signal) + ")").c_str() : "");
    }
    if (signal) SetExitStatus(StopSignals::ExitCode(signal));
    return {};
  };
}

}  // namespace
}  // namespace floornav::app
