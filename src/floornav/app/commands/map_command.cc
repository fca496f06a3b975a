// floornav map --recording DIR|FILE.mcap [--camera camera.yaml] [--use-truth-pose] [--use-labels]
//              -o map.yaml [--png map.png] [--votes map.votes] [--resume map.votes]
//              [--every N] [--max-frames N] [--json]
// Replays a recording (a folder, robot/recording.h, or an MCAP file recorded with its inputs,
// foxglove/recording_source.h) into the vote grid (paper §4) through the
// frames-to-map pipeline (mapping/frame_pipeline.h): each frame is segmented (or the
// recording's ground-truth labels are used with --use-labels), placed with the odometry pose
// (aligned to the first true pose when there is one) or the true pose, and integrated with its
// sonar ranges. Writes a ROS map_server map, optionally a picture and the raw votes.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/camera/camera_file.h"
#include "floornav/core/image_io.h"
#include "floornav/core/json_text.h"
#include "floornav/core/progress.h"
#include "floornav/foxglove/recording_source.h"
#include "floornav/mapping/frame_pipeline.h"
#include "floornav/mapping/map_image.h"
#include "floornav/mapping/map_io.h"
#include "floornav/mapping/vote_grid.h"
#include "floornav/mapping/vote_io.h"
#include "floornav/robot/recording.h"
#include "floornav/sim/renderer.h"
#include "floornav/sim/sim_cli.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::app {
namespace {

namespace fs = std::filesystem;

struct MapArgs {
  std::string recording;
  std::string camera;
  bool use_truth_pose = false;
  bool use_labels = false;
  std::string output;
  std::string png;
  std::string votes;
  std::string resume;
  int every = 1;
  int max_frames = 0;
  int png_scale = 2;
};

double Ms(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

Expected<void> CheckOutputPath(const std::string& path, const char* flag, const char* ext) {
  if (path.empty()) return {};
  const fs::path p(path);
  if (p.extension() != ext && !(std::string(ext) == ".yaml" && p.extension() == ".yml")) {
    return MakeError(ErrorCode::kUsage, "{} must name a {} file, got '{}'", flag, ext, path);
  }
  std::error_code ec;
  if (!p.parent_path().empty() && !fs::is_directory(p.parent_path(), ec)) {
    return MakeError(ErrorCode::kUsage, "{}: directory {} does not exist", flag,
                     p.parent_path().string());
  }
  return {};
}

cv::Mat LabelsToMask(const cv::Mat& labels) {
  // Recordings store labels for display (0, 100, 200); raw 0/1/2 is accepted too.
  cv::Mat mask;
  cv::compare(sim::LabelsFromDisplay(labels), cv::Scalar(sim::kLabelFloor), mask, cv::CMP_EQ);
  return mask;
}

// The pipeline's parts for this recording: no segmentation with --use-labels, and the sonar
// (when it votes) capped at the recording's sonar range.
Expected<mapping::FramePipelineSetup> PipelineSetup(const MapArgs& args,
                                                    const FloornavConfig& config,
                                                    const robot::RecordingHeader& header,
                                                    const camera::FloorCamera& cam) {
  const mapping::MappingOptions& options = config.mapping;
  mapping::FramePipelineSetup setup;
  setup.camera = cam;
  if (!args.use_labels) {
    if (auto ok = vision::Validate(config.vision); !ok)
      return tl::unexpected(Annotate(ok.error(), "vision"));
    setup.segmentation = config.vision;
  }
  setup.frame = options.frame;
  setup.resolution_m = options.grid.resolution_m;
  if (options.use_sonar && !header.sonar_poses.empty()) {
    setup.sonar = options.sonar;
    setup.sonar->max_range_m = std::min(setup.sonar->max_range_m, header.sonar_max_range_m);
    setup.sonar_poses = header.sonar_poses;
  }
  return setup;
}

// Where the frame is placed: its true pose with --use-truth-pose, else its odometry in the map.
Expected<Pose2> FramePose(const MapArgs& args, const robot::RecordedFrame& frame,
                          const Pose2& T_map_odom, const std::string& where) {
  if (!args.use_truth_pose) return T_map_odom * frame.odom_pose;
  if (!frame.true_pose) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "{} has no true pose (a robot recording?): drop --use-truth-pose", where);
  }
  return *frame.true_pose;
}

// The frame's camera image, or its ground-truth floor mask with --use-labels.
Expected<mapping::PipelineFrame> ReadFrameImage(const MapArgs& args,
                                                const robot::RecordedFrame& frame,
                                                const foxglove::FrameImages& images,
                                                const std::string& where) {
  mapping::PipelineFrame in;
  if (args.use_labels) {
    if (frame.labels.empty()) {
      return MakeError(ErrorCode::kInvalidArgument,
                       "{} has no label image (not a simulator recording?): drop --use-labels",
                       where);
    }
    auto labels = images.Labels();
    if (!labels) return tl::unexpected(Annotate(labels.error(), where));
    in.floor_mask = LabelsToMask(*labels);
  } else {
    auto image = images.Camera();
    if (!image) return tl::unexpected(Annotate(image.error(), where));
    in.bgr = *image;
  }
  return in;
}

Expected<void> Run(const MapArgs& args, const GlobalOptions& globals) {
  for (auto check :
       {CheckOutputPath(args.output, "-o", ".yaml"), CheckOutputPath(args.png, "--png", ".png"),
        CheckOutputPath(args.votes, "--votes", ".votes")}) {
    if (!check) return check;
  }
  auto config = LoadFloornavConfig(globals);
  if (!config) return tl::unexpected(config.error());
  const mapping::MappingOptions& options = config->mapping;

  auto recording = foxglove::RecordingSource::Open(args.recording);
  if (!recording) return tl::unexpected(recording.error());
  const std::vector<robot::RecordedFrame>& frames = (*recording)->frames();
  if (frames.empty()) {
    return MakeError(ErrorCode::kInvalidArgument, "{}: the recording has no frames",
                     args.recording);
  }
  camera::FloorCamera cam = (*recording)->header().camera;
  if (!args.camera.empty()) {
    auto file = camera::LoadCameraFile(args.camera);
    if (!file) return tl::unexpected(file.error());
    cam = file->camera;
  }
  // Odometry is in its own frame; put its start on the first true pose when the recording has
  // one, so odometry and truth maps are comparable (and drift shows).
  Pose2 T_map_odom;
  const auto& first = frames.front();
  if (first.true_pose) T_map_odom = *first.true_pose * Inverse(first.odom_pose);

  auto setup = PipelineSetup(args, *config, (*recording)->header(), cam);
  if (!setup) return tl::unexpected(setup.error());
  auto pipeline = mapping::FramePipeline::Make(std::move(*setup));
  if (!pipeline) return tl::unexpected(Annotate(pipeline.error(), "camera"));

  mapping::VoteGrid grid(options.grid);
  if (!args.resume.empty()) {
    auto loaded = mapping::LoadVotes(args.resume);
    if (!loaded) return tl::unexpected(loaded.error());
    if (std::abs(loaded->resolution_m() - options.grid.resolution_m) > 1e-9) {
      return MakeError(ErrorCode::kInvalidArgument,
                       "{}: votes at {} m resolution, but mapping.grid.resolution_m is {} m",
                       args.resume, loaded->resolution_m(), options.grid.resolution_m);
    }
    grid = std::move(*loaded);
  }

  std::vector<double> integrate_ms, segment_ms;
  std::vector<Pose2> true_traj, est_traj;
  long frames_used = 0;
  const long total = static_cast<long>(frames.size());
  Progress progress("map", total, stderr, !globals.json);
  const auto t_start = std::chrono::steady_clock::now();
  auto mapped = (*recording)
                    ->ForEachFrame([&](std::size_t k, const robot::RecordedFrame& frame,
                                       const foxglove::FrameImages& images) -> Expected<bool> {
                      progress.Update(static_cast<long>(k));
                      if (k % static_cast<std::size_t>(std::max(1, args.every)) != 0) return true;
                      if (args.max_frames > 0 && frames_used >= args.max_frames) return false;
                      const std::string where =
                          fmt::format("{}: frame {}", args.recording, frame.index);
                      auto T_map_base = FramePose(args, frame, T_map_odom, where);
                      if (!T_map_base) return tl::unexpected(T_map_base.error());
                      if (frame.true_pose) true_traj.push_back(*frame.true_pose);
                      est_traj.push_back(*T_map_base);

                      const auto t_read = std::chrono::steady_clock::now();
                      auto in = ReadFrameImage(args, frame, images, where);
                      if (!in) return tl::unexpected(in.error());
                      const double read_ms = Ms(std::chrono::steady_clock::now() - t_read);
                      in->T_map_base = *T_map_base;
                      // A frame whose ranges do not match the header's transducers gives no sonar
                      // votes.
                      if (pipeline->votes_sonar() &&
                          frame.sonar_ranges_m.size() == pipeline->sonar_poses().size())
                        in->sonar_ranges_m = frame.sonar_ranges_m;
                      auto votes = pipeline->AddFrame(*in, grid);
                      if (!votes) return tl::unexpected(Annotate(votes.error(), where));
                      segment_ms.push_back(read_ms + votes->segment_ms);
                      integrate_ms.push_back(votes->integrate_ms);
                      ++frames_used;
                      return true;
                    });
  if (!mapped) return tl::unexpected(mapped.error());
  progress.Finish();
  const double total_ms = Ms(std::chrono::steady_clock::now() - t_start);

  const mapping::OccupancyGrid occ = grid.ToOccupancyGrid();
  if (occ.width() == 0) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "{}: no frame voted anything (is the camera file for this recording?)",
                     args.recording);
  }
  if (auto ok = mapping::SaveRosMap(occ, args.output); !ok) return ok;
  if (!args.votes.empty()) {
    if (auto ok = mapping::SaveVotes(grid, args.votes); !ok) return ok;
  }
  if (!args.png.empty()) {
    mapping::MapDrawing drawing;
    drawing.robot_radius_m = robot::BoundingRadiusM(config->robot.footprint);
    drawing.true_trajectory = true_traj;
    drawing.estimated_trajectory = args.use_truth_pose ? std::vector<Pose2>{} : est_traj;
    if (!est_traj.empty()) drawing.robot = est_traj.back();
    drawing.scale = args.png_scale;
    if (auto ok = mapping::SaveMapImage(mapping::RenderVoteGridImage(grid, drawing), args.png);
        !ok) {
      return ok;
    }
  }
  const mapping::VoteGridStats s = grid.Stats();
  const double area_m2 =
      (s.free_cells + s.occupied_cells) * grid.resolution_m() * grid.resolution_m();
  if (globals.json) {
    nlohmann::json j;
    j["frames"] = frames_used;
    j["poses"] = args.use_truth_pose ? "truth" : "odometry";
    j["masks"] = args.use_labels ? "labels" : "vision";
    j["free_cells"] = s.free_cells;
    j["occupied_cells"] = s.occupied_cells;
    j["tiles"] = s.tiles;
    j["bytes"] = s.bytes_allocated;
    j["mapped_m2"] = area_m2;
    j["bytes_per_mapped_m2"] = s.bytes_per_mapped_m2;
    j["integrate_ms_median"] = Median(integrate_ms);
    j["segment_ms_median"] = Median(segment_ms);
    j["total_ms"] = total_ms;
    j["map"] = args.output;
    j["width"] = occ.width();
    j["height"] = occ.height();
    std::printf("%s\n", JsonText(j).c_str());
    return {};
  }
  std::printf("frames: %ld integrated (%s poses, %s masks)\n", frames_used,
              args.use_truth_pose ? "true" : "odometry", args.use_labels ? "label" : "vision");
  std::printf("cells: %zu free, %zu obstacle (%.1f m2 mapped)\n", s.free_cells, s.occupied_cells,
              area_m2);
  std::printf("memory: %zu tiles, %zu bytes (%.0f bytes per mapped m2)\n", s.tiles,
              s.bytes_allocated, s.bytes_per_mapped_m2);
  std::printf("time per frame: integrate %.3f ms, %s %.2f ms (medians); total %.1f s\n",
              Median(integrate_ms), args.use_labels ? "read labels" : "segment", Median(segment_ms),
              total_ms / 1000);
  std::printf("map: %s (%d x %d cells, %.3f m)\n", args.output.c_str(), occ.width(), occ.height(),
              grid.resolution_m());
  return {};
}

FLOORNAV_COMMAND(map, "map", "Build a vote-grid map from a recording (ROS map_server output)") {
  auto args = std::make_shared<MapArgs>();
  cmd.add_option("--recording", args->recording,
                 "recording folder, or MCAP file recorded with its inputs (floornav record "
                 "[--mcap])")
      ->required();
  cmd.add_option("--camera", args->camera,
                 "camera file (default: the camera stored in the recording)");
  cmd.add_flag("--use-truth-pose", args->use_truth_pose,
               "place frames at the true poses (simulator recordings; for evaluation)");
  cmd.add_flag("--use-labels", args->use_labels,
               "use the recording's ground-truth labels instead of segmenting the images");
  cmd.add_option("-o,--output", args->output, "map YAML to write (image beside it, .pgm)")
      ->required();
  cmd.add_option("--png", args->png, "also write a picture of the map and trajectories");
  cmd.add_option("--png-scale", args->png_scale, "picture pixels per cell")
      ->check(CLI::Range(1, 16));
  cmd.add_option("--votes", args->votes, "also write the raw votes (lossless, for --resume)");
  cmd.add_option("--resume", args->resume, "start from these raw votes");
  cmd.add_option("--every", args->every, "integrate every Nth frame")->check(CLI::Range(1, 1000));
  cmd.add_option("--max-frames", args->max_frames, "stop after N integrated frames (0: all)")
      ->check(CLI::Range(0, 100000000));
  return [args](const GlobalOptions& globals) { return Run(*args, globals); };
}

}  // namespace
}  // namespace floornav::app
