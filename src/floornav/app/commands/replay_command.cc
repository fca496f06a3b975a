#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/core/file_util.h"
#include "floornav/core/image_io.h"
#include "floornav/core/json_text.h"
#include "floornav/core/progress.h"
#include "floornav/foxglove/recording_source.h"
#include "floornav/mapping/map_image.h"
#include "floornav/mapping/map_io.h"
#include "floornav/nav/navigator.h"
#include "floornav/robot/recording.h"

namespace floornav::app {
namespace {

struct ReplayArgs {
  std::string recording;
  std::string out_dir = "out/replay";
  std::string goal;
  bool no_progress = false;
};

// Re-runs the navigator offline on a recording (docs/recording-format.md): every frame is fed to
// the navigator, whose frame pipeline (mapping::FramePipeline, the one the map command uses)
// segments it and integrates it at its recorded odometry pose; the sonar is checked, and with
// --goal the navigator plans and computes the commands it would have sent (open loop).
FLOORNAV_COMMAND(replay, "replay",
                 "Re-run the navigation pipeline offline on a recording; writes the map and the "
                 "commands the navigator would have sent") {
  auto args = std::make_shared<ReplayArgs>();
  cmd.add_option("--recording", args->recording,
                 "recording folder, or MCAP file recorded with its inputs (record --mcap, "
                 "mission --mcap)")
      ->required();
  cmd.add_option("--out", args->out_dir, "output folder")->capture_default_str();
  cmd.add_option("--goal", args->goal, "also plan to this goal x,y (odom frame of the start)");
  cmd.add_flag("--no-progress", args->no_progress, "no progress display on stderr");
  return [args](const GlobalOptions& globals) -> Expected<void> {
    auto config = LoadFloornavConfig(globals);
    if (!config) return tl::unexpected(config.error());
    auto source = foxglove::RecordingSource::Open(args->recording);
    if (!source) return tl::unexpected(source.error());
    const robot::RecordingHeader& header = (*source)->header();
    const std::size_t frame_count = (*source)->frames().size();
    if (frame_count == 0)
      return MakeError(ErrorCode::kParse, "{}: the recording has no frames", args->recording);
    std::vector<robot::SonarTransducer> layout;
    for (const Pose2& p : header.sonar_poses) layout.push_back({p});
    const nav::NavigatorOptions options = nav::MakeNavigatorOptions(
        config->nav, config->vision, config->mapping, config->planning, config->localization);
    if (auto ok = nav::Validate(options); !ok) return tl::unexpected(ok.error());
    nav::Navigator navigator(header.camera, options, layout);
    std::optional<Point2> goal;
    if (!args->goal.empty()) {
      double x = 0, y = 0;
      if (std::sscanf(args->goal.c_str(), "%lf,%lf", &x, &y) != 2 || !std::isfinite(x) ||
          !std::isfinite(y))
        return MakeError(ErrorCode::kUsage, "--goal {}: expected x,y in metres", args->goal);
      goal = Point2{x, y};
    }
    Progress progress("replay", static_cast<long>(frame_count), stderr,
                      !args->no_progress && !globals.json);
    std::string csv = "time_s,odom_x,odom_y,odom_yaw,cmd_linear_mps,cmd_angular_radps,mode\n";
    std::vector<Pose2> true_traj;
    double sum_err = 0.0;
    int n_err = 0;
    bool first = true;
    auto replayed =
        (*source)->ForEachFrame([&](std::size_t i, const robot::RecordedFrame& f,
                                    const foxglove::FrameImages& images) -> Expected<bool> {
          nav::SensorInputs in;
          in.now = FromSeconds(f.time_s);
          in.odometry.stamp = in.now;
          in.odometry.T_odom_base = f.odom_pose;
          if (!f.sonar_ranges_m.empty()) {
            robot::SonarScan scan;
            scan.stamp = in.now;
            scan.ranges_m = f.sonar_ranges_m;
            scan.max_range_m = header.sonar_max_range_m;
            in.sonar = scan;
          }
          if (!f.image.empty()) {
            auto image = images.Camera();
            if (!image) return tl::unexpected(image.error());
            in.frame = robot::Frame{in.now, *image};
          }
          const nav::VelocityCommand c = navigator.Update(in);
          if (first) {
            // The map frame is the recording's world frame when it has ground truth.
            if (f.true_pose) navigator.SetPose(*f.true_pose);
            if (goal) (void)navigator.SetGoal(*goal);
            first = false;
          }
          const nav::NavigatorState s = navigator.State();
          if (f.true_pose) {
            true_traj.push_back(*f.true_pose);
            sum_err += Distance(f.true_pose->translation(), s.T_map_base.translation());
            ++n_err;
          }
          csv += fmt::format("{:.3f},{:.4f},{:.4f},{:.4f},{:.3f},{:.3f},{}\n", f.time_s,
                             f.odom_pose.x, f.odom_pose.y, f.odom_pose.yaw_rad, c.linear_mps,
                             c.angular_radps, nav::ToString(s.mode));
          progress.Update(static_cast<long>(i + 1));
          return true;
        });
    if (!replayed) return tl::unexpected(replayed.error());
    progress.Finish();
    const nav::NavigatorState s = navigator.State();
    if (auto ok = EnsureDirectory(args->out_dir); !ok) return tl::unexpected(ok.error());
    const std::string dir = args->out_dir + "/";
    const mapping::OccupancyGrid map = navigator.MapSnapshot();
    if (auto ok = mapping::SaveRosMap(map, dir + "map.yaml"); !ok)
      return tl::unexpected(ok.error());
    mapping::MapDrawing drawing;
    drawing.robot_radius_m = robot::BoundingRadiusM(config->robot.footprint);
    drawing.true_trajectory = true_traj;
    drawing.estimated_trajectory = s.trajectory;
    drawing.path = s.path.waypoints;
    if (goal) drawing.goals.push_back(*goal);
    drawing.robot = s.T_map_base;
    if (auto ok = mapping::SaveMapImage(mapping::RenderMapImage(map, drawing), dir + "map.png");
        !ok)
      return tl::unexpected(ok.error());
    if (auto ok = WriteFileAtomic(dir + "commands.csv", csv); !ok)
      return tl::unexpected(ok.error());
    nlohmann::json report = {
        {"recording", args->recording},
        {"frames", frame_count},
        {"format", std::string((*source)->kind())},
        {"frames_processed", s.timings.frames},
        {"last_segment_ms", s.timings.segment_ms},
        {"mean_pose_error_m", n_err > 0 ? nlohmann::json(sum_err / n_err) : nlohmann::json()},
        {"mode", std::string(nav::ToString(s.mode))},
        {"status", s.status_text},
        {"sonar_stops", s.timings.sonar_stops},
        {"give_ways", s.timings.give_ways},
        {"plans", s.timings.plans}};
    if (auto ok = WriteFileAtomic(dir + "replay.json", JsonText(report, 2) + "\n"); !ok)
      return tl::unexpected(ok.error());
    if (globals.json) {
      std::fputs((JsonText(report, 2) + "\n").c_str(), stdout);
    } else {
      std::printf("replayed %zu frames of %s: map %dx%d cells, status: %s\n", frame_count,
                  args->recording.c_str(), map.width(), map.height(), s.status_text.c_str());
      std::printf("  wrote %s{map.yaml,map.pgm,map.png,commands.csv,replay.json}\n", dir.c_str());
    }
    return {};
  };
}

}  // namespace
}  // namespace floornav::app
