// floornav calibrate floor --square 0.21 IMAGE... -o floor.yaml
// floornav calibrate floor --chessboard COLSxROWS --square-size S IMAGE... -o floor.yaml
// floornav calibrate robot --floor floor.yaml --views views.csv -o camera.yaml
// floornav calibrate sim --world W -o camera.yaml
// The paper's two calibration phases (docs/calibration.md); --json prints the residuals and the
// fitted parameters.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/camera/procedure.h"
#include "floornav/core/file_util.h"
#include "floornav/core/image_io.h"
#include "floornav/core/json_text.h"
#include "floornav/eval/sim_calibration.h"

namespace floornav::app {
namespace {

namespace fs = std::filesystem;
using camera::TargetDescription;

std::string UtcNow() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

struct Images {
  std::vector<cv::Mat> images;
  int width = 0;
  int height = 0;
};

// Reads every image, refusing sizes that differ from the first (or from `expected`).
Expected<Images> ReadImages(const std::vector<std::string>& paths, int expected_w = 0,
                            int expected_h = 0, const std::string& expected_from = "") {
  Images out;
  out.width = expected_w;
  out.height = expected_h;
  std::string first = expected_from;
  for (const auto& path : paths) {
    auto image = ReadColorImage(path);
    if (!image) return tl::unexpected(image.error());
    if (out.width == 0) {
      out.width = image->cols;
      out.height = image->rows;
      first = "the first image (" + path + ")";
    } else if (image->cols != out.width || image->rows != out.height) {
      return MakeError(ErrorCode::kInvalidArgument,
                       "{}: image size {}x{} differs from {}x{} of {}: every view must come from "
                       "the same camera at the same resolution",
                       path, image->cols, image->rows, out.width, out.height, first);
    }
    out.images.push_back(std::move(*image));
  }
  return out;
}

struct FloorArgs {
  std::vector<std::string> images;
  double square_m = 0.21;
  std::string chessboard;
  double square_size_m = 0;
  std::string intrinsics;
  std::string output;
  std::string save_detections;
};

struct RobotArgs {
  std::string floor;
  std::string views;
  std::string output;
  std::string save_detections;
};

// Draws detected target points for --save-detections.
Expected<void> WriteDetectionImage(const std::string& dir, const std::string& image_path,
                                   const cv::Mat& image, const TargetDescription& target,
                                   const std::vector<Point2>& points) {
  const cv::Mat out = camera::DrawTarget(image, target, points);
  const std::string name = fs::path(image_path).stem().string() + ".detection.png";
  return WriteImageAtomic((fs::path(dir) / name).string(), out);
}

Expected<TargetDescription> TargetFromArgs(const FloorArgs& a) {
  if (!a.chessboard.empty()) {
    auto size = camera::ParseBoardSize(a.chessboard);
    if (!size) return tl::unexpected(size.error());
    if (!(a.square_size_m > 0)) {
      return MakeError(ErrorCode::kUsage,
                       "--chessboard needs --square-size S (the side of one chessboard square, "
                       "m; any unit works if you use it everywhere)");
    }
    return TargetDescription::Chessboard(size->first, size->second, a.square_size_m);
  }
  if (!(a.square_m > 0) || !std::isfinite(a.square_m)) {
    return MakeError(ErrorCode::kUsage, "--square must be a positive side length in metres");
  }
  return TargetDescription::Square(a.square_m);
}

Expected<void> RunFloor(const FloorArgs& args, const GlobalOptions& globals) {
  auto config = LoadFloornavConfig(globals);
  if (!config) return tl::unexpected(config.error());
  auto target = TargetFromArgs(args);
  if (!target) return tl::unexpected(target.error());
  std::optional<camera::LensModel> lens;
  int lens_w = 0, lens_h = 0;
  if (!args.intrinsics.empty()) {
    auto intrinsics = camera::LoadIntrinsics(args.intrinsics);
    if (!intrinsics) return tl::unexpected(intrinsics.error());
    lens = intrinsics->lens;
    lens_w = intrinsics->width_px;
    lens_h = intrinsics->height_px;
  }
  auto images = ReadImages(args.images, lens_w, lens_h,
                           lens_w > 0 ? "the intrinsics file (" + args.intrinsics + ")" : "");
  if (!images) return tl::unexpected(images.error());
  if (!args.save_detections.empty()) {
    if (auto ok = EnsureDirectory(args.save_detections); !ok) return ok;
  }
  std::vector<std::vector<Point2>> views;
  for (std::size_t i = 0; i < args.images.size(); ++i) {
    auto points = camera::DetectTarget(images->images[i], *target, config->camera.square);
    if (!points)
      return MakeError(points.error().code, "{}: {}", args.images[i], points.error().message);
    if (!args.save_detections.empty()) {
      if (auto ok = WriteDetectionImage(args.save_detections, args.images[i], images->images[i],
                                        *target, *points);
          !ok)
        return ok;
    }
    views.push_back(camera::UndistortPoints(lens, *points));
  }
  auto phase1 = camera::CalibrateFloor(*target, views, config->camera.phase1);
  if (!phase1) return tl::unexpected(phase1.error());
  auto file =
      camera::MakeFloorFile(images->width, images->height, *target, *phase1, lens, UtcNow());
  if (!file) return tl::unexpected(file.error());
  if (auto ok = camera::SaveCameraFile(args.output, *file, config->camera.file); !ok) return ok;
  if (globals.json) {
    nlohmann::json j = {{"output", args.output},
                        {"images", args.images},
                        {"camera", camera::CameraFileJson(*file)},
                        {"phase1", camera::Phase1Json(*phase1)}};
    std::puts(JsonText(j, 2).c_str());
  } else {
    std::fputs(camera::Phase1Text(*phase1).c_str(), stdout);
    std::printf("wrote %s (%s, %dx%d)\n", args.output.c_str(), camera::Describe(*target).c_str(),
                images->width, images->height);
  }
  return {};
}

Expected<void> RunRobot(const RobotArgs& args, const GlobalOptions& globals) {
  auto config = LoadFloornavConfig(globals);
  if (!config) return tl::unexpected(config.error());
  auto floor = camera::LoadCameraFile(args.floor, config->camera.file);
  if (!floor) return tl::unexpected(floor.error());
  auto text = ReadFile(args.views);
  if (!text) return tl::unexpected(text.error());
  auto rows = camera::ParseViewsCsv(*text, args.views);
  if (!rows) return tl::unexpected(rows.error());
  const fs::path base = fs::path(args.views).parent_path();
  std::vector<std::string> paths;
  std::vector<Pose2> odometry;
  for (const auto& row : *rows) {
    const fs::path p(row.image);
    paths.push_back(p.is_absolute() ? p.string() : (base / p).string());
    odometry.push_back(row.T_odom_base);
  }
  auto images = ReadImages(paths, floor->camera.width_px, floor->camera.height_px,
                           "the floor calibration (" + args.floor + ")");
  if (!images) return tl::unexpected(images.error());
  if (!args.save_detections.empty()) {
    if (auto ok = EnsureDirectory(args.save_detections); !ok) return ok;
  }
  std::vector<std::vector<Point2>> pixels;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    auto points = camera::DetectTarget(images->images[i], floor->target, config->camera.square);
    if (!points) {
      return MakeError(points.error().code, "{} ({}:{}): {}", paths[i], args.views, (*rows)[i].line,
                       points.error().message);
    }
    if (!args.save_detections.empty()) {
      if (auto ok = WriteDetectionImage(args.save_detections, paths[i], images->images[i],
                                        floor->target, *points);
          !ok)
        return ok;
    }
    pixels.push_back(*points);
  }
  auto views = camera::MakeRobotViews(floor->camera, odometry, pixels);
  if (!views) return tl::unexpected(views.error());
  auto phase2 =
      camera::CalibrateRobot(*views, camera::Symmetries(floor->target), config->camera.phase2);
  if (!phase2) return tl::unexpected(phase2.error());
  const camera::CameraFile file =
      camera::WithRobotCalibration(*floor, *phase2, static_cast<int>(views->size()), UtcNow());
  if (auto ok = camera::SaveCameraFile(args.output, file, config->camera.file); !ok) return ok;
  if (globals.json) {
    nlohmann::json j = {{"output", args.output},
                        {"views", paths},
                        {"camera", camera::CameraFileJson(file)},
                        {"phase2", camera::Phase2Json(*phase2)}};
    std::puts(JsonText(j, 2).c_str());
  } else {
    std::fputs(camera::Phase2Text(*phase2).c_str(), stdout);
    std::printf("wrote %s\n", args.output.c_str());
  }
  return {};
}

// `calibrate sim --world W -o camera.yaml [--save-views DIR]`.
struct SimCalibrationArgs {
  std::string world = "office";
  std::string output;
  std::string save_views;
  double square_m = 0.21;
};

void AddSimCalibrationOptions(CLI::App& cmd, SimCalibrationArgs& args) {
  cmd.add_option("--world", args.world, "world: 'office' or a world/ROS map YAML")
      ->default_val("office");
  cmd.add_option("-o,--output", args.output, "camera file to write (YAML)")->required();
  cmd.add_option("--square", args.square_m, "side of the white square (m)")->default_val(0.21);
  cmd.add_option("--save-views", args.save_views,
                 "write the rendered views (PNG) and views.csv to this folder");
}

// DIR/viewNN.png and DIR/views.csv (image, odometry x, y, yaw): the views the procedure kept.
Expected<void> WriteViews(const std::string& dir, const eval::SimCalibrationResult& result) {
  if (auto ok = EnsureDirectory(dir); !ok) return ok;
  std::string csv = "image,x_m,y_m,yaw_rad\n";
  for (std::size_t i = 0; i < result.images.size(); ++i) {
    const std::string name = fmt::format("view{:02d}.png", i);
    const auto path = (std::filesystem::path(dir) / name).string();
    if (auto ok = WriteImageAtomic(path, result.images[i]); !ok) return ok;
    const Pose2& p = result.odometry[i];
    csv += fmt::format("{},{:.6f},{:.6f},{:.6f}\n", name, p.x, p.y, p.yaw_rad);
  }
  return WriteFileAtomic((std::filesystem::path(dir) / "views.csv").string(), csv);
}

void PrintSimCalibration(const SimCalibrationArgs& args, const eval::SimCalibrationResult& result,
                         bool json) {
  const eval::TruthCheck& t = result.truth;
  if (json) {
    nlohmann::json j = {{"output", args.output},
                        {"world", args.world},
                        {"views", result.images.size()},
                        {"camera", camera::CameraFileJson(result.file)},
                        {"phase1", camera::Phase1Json(result.phase1)},
                        {"phase2", camera::Phase2Json(result.phase2)},
                        {"truth_check",
                         {{"median_error_m", t.median_error_m},
                          {"max_error_m", t.max_error_m},
                          {"points", t.points},
                          {"alpha_error_deg", t.alpha_error_deg},
                          {"dx_error_mm", t.dx_error_mm},
                          {"dy_error_mm", t.dy_error_mm}}}};
    std::puts(JsonText(j, 2).c_str());
    return;
  }
  std::printf("%zu views of the square\n", result.images.size());
  std::fputs(camera::Phase1Text(result.phase1).c_str(), stdout);
  std::fputs(camera::Phase2Text(result.phase2).c_str(), stdout);
  std::printf(
      "against the true camera: floor points to 3 m: median %.1f mm, max %.1f mm; alpha %+.3f "
      "deg, dx %+.1f mm, dy %+.1f mm\n",
      1000 * t.median_error_m, 1000 * t.max_error_m, t.alpha_error_deg, t.dx_error_mm,
      t.dy_error_mm);
  std::printf("wrote %s\n", args.output.c_str());
}

// The procedure in the simulator (eval::CalibrateInSimulator), then its files and its figures.
Expected<void> RunSimCalibration(const SimCalibrationArgs& args, const GlobalOptions& globals) {
  auto config = LoadFloornavConfig(globals);
  if (!config) return tl::unexpected(config.error());
  auto world = sim::LoadWorld(args.world);
  if (!world) return tl::unexpected(world.error());
  eval::SimCalibrationOptions options;
  options.square_side_m = args.square_m;
  options.date = UtcNow();
  auto result = eval::CalibrateInSimulator(*world, config->sim, config->camera, options);
  if (!result) return tl::unexpected(result.error());
  if (!args.save_views.empty()) {
    if (auto ok = WriteViews(args.save_views, *result); !ok) return ok;
  }
  if (auto ok = camera::SaveCameraFile(args.output, result->file, config->camera.file); !ok)
    return ok;
  PrintSimCalibration(args, *result, globals.json);
  return {};
}

FLOORNAV_COMMAND(calibrate, "calibrate",
                 "Calibrate the camera (paper §2): floor (phase 1), robot (phase 2), sim") {
  cmd.require_subcommand(1);
  auto floor_args = std::make_shared<FloorArgs>();
  CLI::App* floor = cmd.add_subcommand(
      "floor", "Phase 1: image -> floor homography from views of a white square or chessboard");
  floor->add_option("images", floor_args->images, "images of the target on the floor")
      ->required()
      ->type_name("IMAGE...");
  floor->add_option("--square", floor_args->square_m, "side of the white square (m)")
      ->default_val(0.21);
  floor->add_option("--chessboard", floor_args->chessboard,
                    "use a chessboard: inner corners COLSxROWS (e.g. 9x6)");
  floor->add_option("--square-size", floor_args->square_size_m,
                    "chessboard square side (m), with --chessboard");
  floor->add_option("--intrinsics", floor_args->intrinsics,
                    "lens intrinsics/distortion (ROS ost.yaml or OpenCV FileStorage)");
  floor->add_option("-o,--output", floor_args->output, "floor file to write (YAML)")->required();
  floor->add_option("--save-detections", floor_args->save_detections,
                    "write <image>.detection.png with the detected target to this folder");

  auto robot_args = std::make_shared<RobotArgs>();
  CLI::App* robot = cmd.add_subcommand(
      "robot", "Phase 2: floor -> robot transform from views of a fixed target with odometry");
  robot->add_option("--floor", robot_args->floor, "floor file from 'calibrate floor'")->required();
  robot
      ->add_option("--views", robot_args->views,
                   "CSV: image,x_m,y_m,yaw_rad per line (odometry when each image was taken)")
      ->required();
  robot->add_option("-o,--output", robot_args->output, "camera file to write (YAML)")->required();
  robot->add_option("--save-detections", robot_args->save_detections,
                    "write <image>.detection.png with the detected target to this folder");

  auto sim_args = std::make_shared<SimCalibrationArgs>();
  CLI::App* sim = cmd.add_subcommand(
      "sim", "The whole procedure in the simulator: square, drive, render, detect, calibrate");
  AddSimCalibrationOptions(*sim, *sim_args);

  return [=](const GlobalOptions& globals) -> Expected<void> {
    if (floor->parsed()) return RunFloor(*floor_args, globals);
    if (robot->parsed()) return RunRobot(*robot_args, globals);
    if (sim->parsed()) return RunSimCalibration(*sim_args, globals);
    return MakeError(ErrorCode::kUsage, "calibrate needs a subcommand: floor, robot or sim");
  };
}

}  // namespace
}  // namespace floornav::app
