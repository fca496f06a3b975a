#include "floornav/app/sim_calibration.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "floornav/app/config.h"
#include "floornav/camera/procedure.h"
#include "floornav/core/file_util.h"
#include "floornav/core/image_io.h"
#include "floornav/core/json_text.h"
#include "floornav/sim/camera_model.h"

namespace floornav::app {

namespace {

// Drives with odometry feedback only (what a real robot knows): rotate in place or move
// straight until the odometry says the goal is reached, then stop and settle.
Expected<void> Settle(sim::Simulator& sim) {
  sim.Stop();
  for (int i = 0;
       i < 100 && (std::abs(sim.TrueLinearMps()) > 1e-4 || std::abs(sim.TrueAngularRadps()) > 1e-4);
       ++i) {
    sim.Step(FromSeconds(0.02));
  }
  return {};
}

Expected<Pose2> Odom(sim::Simulator& sim) {
  auto o = sim.ReadOdometry();
  if (!o) return tl::unexpected(o.error());
  return o->T_odom_base;
}

Expected<void> RotateTo(sim::Simulator& sim, double yaw_odom) {
  for (int i = 0; i < 2000; ++i) {
    auto p = Odom(sim);
    if (!p) return tl::unexpected(p.error());
    const double e = AngleDifference(yaw_odom, p->yaw_rad);
    if (std::abs(e) < 0.002) return Settle(sim);
    const double w = std::clamp(1.5 * e, -0.4, 0.4);
    const double w_min = std::copysign(0.03, e);
    sim.SetVelocity(0.0, std::abs(w) < 0.03 ? w_min : w);
    sim.Step(FromSeconds(0.02));
  }
  return MakeError(ErrorCode::kTimeout, "calibration drive: rotation did not converge");
}

// Straight along the current heading to the odometry point's projection on that line.
Expected<void> DriveTo(sim::Simulator& sim, Point2 goal_odom) {
  const int collisions = sim.CollisionCount();
  for (int i = 0; i < 5000; ++i) {
    auto p = Odom(sim);
    if (!p) return tl::unexpected(p.error());
    const Point2 heading{std::cos(p->yaw_rad), std::sin(p->yaw_rad)};
    const double e = Dot(goal_odom - p->translation(), heading);
    if (std::abs(e) < 0.001) return Settle(sim);
    double v = std::clamp(1.0 * e, -0.2, 0.2);
    if (std::abs(v) < 0.02) v = std::copysign(0.02, e);
    sim.SetVelocity(v, 0.0);
    sim.Step(FromSeconds(0.02));
    if (sim.CollisionCount() > collisions) {
      return MakeError(ErrorCode::kStartBlocked,
                       "calibration drive: the robot hit something while moving to a view; start "
                       "in open floor space");
    }
  }
  return MakeError(ErrorCode::kTimeout, "calibration drive: did not reach the view pose");
}

std::vector<Point2> SquareCornersWorld(const sim::FloorSquare& sq) {
  std::vector<Point2> out;
  const double h = 0.5 * sq.side_m;
  for (const Point2 c : {Point2{-h, -h}, Point2{h, -h}, Point2{h, h}, Point2{-h, h}}) {
    out.push_back(sq.pose * c);
  }
  return out;
}

TruthCheck CheckAgainstTruth(const camera::FloorCamera& fitted, const camera::FloorCamera& truth,
                             const Pose2& true_pose0, const sim::FloorSquare& square,
                             const std::vector<Point2>& detected0) {
  TruthCheck t;
  std::vector<double> errors;
  for (double x = 0.0; x <= 3.0; x += 0.05) {
    for (double y = -2.0; y <= 2.0; y += 0.05) {
      const auto px = camera::BaseToPixel(truth, {x, y});
      if (!px || px->x < 0 || px->y < 0 || px->x > truth.width_px - 1 ||
          px->y > truth.height_px - 1)
        continue;
      const auto b = camera::PixelToBase(fitted, *px);
      errors.push_back(b ? Distance(*b, {x, y}) : 1e9);
    }
  }
  if (!errors.empty()) {
    std::sort(errors.begin(), errors.end());
    t.median_error_m = errors[errors.size() / 2];
    t.max_error_m = errors.back();
    t.points = static_cast<int>(errors.size());
  }
  // The true F: the square's corner the detector called 0 in the first view, x along 0 -> 1.
  const auto corners = SquareCornersWorld(square);
  std::vector<Point2> base;
  for (const auto& c : corners) base.push_back(Inverse(true_pose0) * c);
  auto nearest = [&](Point2 px) {
    int best = 0;
    double best_d = 1e18;
    for (int j = 0; j < 4; ++j) {
      const auto p = camera::BaseToPixel(truth, base[j]);
      const double d = p ? Distance(*p, px) : 1e18;
      if (d < best_d) {
        best_d = d;
        best = j;
      }
    }
    return best;
  };
  const int i0 = nearest(detected0[0]), i1 = nearest(detected0[1]);
  t.true_T_base_floor = {base[i0].x, base[i0].y,
                         std::atan2(base[i1].y - base[i0].y, base[i1].x - base[i0].x)};
  t.alpha_error_deg =
      RadToDeg(AngleDifference(fitted.T_base_floor.yaw_rad, t.true_T_base_floor.yaw_rad));
  t.dx_error_mm = 1000 * (fitted.T_base_floor.x - t.true_T_base_floor.x);
  t.dy_error_mm = 1000 * (fitted.T_base_floor.y - t.true_T_base_floor.y);
  return t;
}

}  // namespace

Expected<SimCalibrationResult> CalibrateInSimulator(sim::World world,
                                                    const sim::SimulatorOptions& sim_options,
                                                    const camera::CameraOptions& camera_options,
                                                    const SimCalibrationOptions& options) {
  if (auto ok = sim::Validate(sim_options); !ok) return tl::unexpected(ok.error());
  const Pose2 start = sim_options.start ? *sim_options.start : world.start;
  const camera::TargetDescription target = camera::TargetDescription::Square(options.square_side_m);
  std::optional<camera::LensModel> lens;
  if (!sim_options.camera.distortion.empty()) {
    // A user with a distorting lens imports its intrinsics first (calibrate floor --intrinsics).
    camera::LensModel l;
    l.K = sim::CameraMatrix(sim_options.camera.intrinsics);
    l.distortion = sim_options.camera.distortion;
    lens = l;
  }

  // Place the square; if the first view cannot see all of it, move it further, as a user would.
  SimCalibrationResult result;
  sim::FloorSquare square;
  std::optional<std::vector<Point2>> first;
  std::string first_error;
  for (int attempt = 0; attempt < 5 && !first; ++attempt) {
    const double d = options.square_distance_m + 0.3 * attempt;
    square = sim::FloorSquare{.pose = start * Pose2{d, 0.0, 0.35}, .side_m = options.square_side_m};
    sim::World w = world;
    w.floor_squares.push_back(square);
    sim::Simulator probe(w, sim_options);
    auto frame = probe.Capture();
    if (!frame) return tl::unexpected(frame.error());
    auto pts = camera::DetectTarget(frame->bgr, target, camera_options.square);
    if (pts) {
      first = *pts;
    } else {
      first_error = pts.error().message;
    }
  }
  if (!first) {
    return MakeError(ErrorCode::kIllPosed,
                     "calibrate sim: the square in front of the robot is not detected: {}",
                     first_error);
  }
  world.floor_squares.push_back(square);
  sim::Simulator sim(world, sim_options);
  Pose2 true_pose0;
  auto origin = Odom(sim);
  if (!origin) return tl::unexpected(origin.error());
  const Pose2 T_odom_start = *origin;
  // The pose sequence: at each stop along a straight line backwards, a view straight ahead,
  // views turned in place each way, and (before the next straight move) a view turned back.
  // Consecutive views are then separated by either a turn in place or a straight move: the
  // motions whose odometry stays accurate (phase 2 takes the headings from the camera).
  auto capture = [&]() -> Expected<void> {
    auto frame = sim.Capture();
    if (!frame) return tl::unexpected(frame.error());
    auto odom = Odom(sim);
    if (!odom) return tl::unexpected(odom.error());
    auto pts = camera::DetectTarget(frame->bgr, target, camera_options.square);
    if (!pts) return {};  // this view does not show the whole square: a user would skip it
    if (result.images.empty()) true_pose0 = sim.TruePose();
    result.images.push_back(frame->bgr.clone());
    result.odometry.push_back(*odom);
    result.detections.push_back(*pts);
    return {};
  };
  for (std::size_t k = 0; k < options.backups_m.size(); ++k) {
    if (k > 0) {
      auto moved = DriveTo(sim, (T_odom_start * Pose2{options.backups_m[k], 0, 0}).translation());
      if (!moved) return tl::unexpected(moved.error());
    }
    for (std::size_t j = 0; j < options.yaws_rad.size(); ++j) {
      // Straight after a move, the first view needs no turn (a turn would join the move).
      if (!(k > 0 && j == 0 && options.yaws_rad[j] == 0.0)) {
        auto turned = RotateTo(sim, T_odom_start.yaw_rad + options.yaws_rad[j]);
        if (!turned) return tl::unexpected(turned.error());
      }
      if (auto ok = capture(); !ok) return tl::unexpected(ok.error());
    }
    if (k + 1 < options.backups_m.size()) {
      auto turned = RotateTo(sim, T_odom_start.yaw_rad);
      if (!turned) return tl::unexpected(turned.error());
      if (auto ok = capture(); !ok) return tl::unexpected(ok.error());
    }
  }
  if (result.images.size() < 3) {
    return MakeError(ErrorCode::kIllPosed,
                     "calibrate sim: only {} views showed the whole square (3 or more needed)",
                     result.images.size());
  }
  std::vector<std::vector<Point2>> undistorted;
  for (const auto& d : result.detections) undistorted.push_back(camera::UndistortPoints(lens, d));
  auto phase1 = camera::CalibrateFloor(target, undistorted, camera_options.phase1);
  if (!phase1) return tl::unexpected(phase1.error());
  const auto& K = sim_options.camera.intrinsics;
  auto floor = camera::MakeFloorFile(K.width_px, K.height_px, target, *phase1, lens, options.date);
  if (!floor) return tl::unexpected(floor.error());
  auto views = camera::MakeRobotViews(floor->camera, result.odometry, result.detections);
  if (!views) return tl::unexpected(views.error());
  auto phase2 = camera::CalibrateRobot(*views, camera::Symmetries(target), camera_options.phase2);
  if (!phase2) return tl::unexpected(phase2.error());
  result.phase1 = *phase1;
  result.phase2 = *phase2;
  result.file = camera::WithRobotCalibration(*floor, *phase2,
                                             static_cast<int>(result.images.size()), options.date);
  result.truth = CheckAgainstTruth(result.file.camera, sim.TrueCamera(), true_pose0, square,
                                   result.detections[0]);
  return result;
}

void AddSimCalibrationOptions(CLI::App& cmd, SimCalibrationArgs& args) {
  cmd.add_option("--world", args.world, "world: 'office' or a world/ROS map YAML")
      ->default_val("office");
  cmd.add_option("-o,--output", args.output, "camera file to write (YAML)")->required();
  cmd.add_option("--square", args.square_m, "side of the white square (m)")->default_val(0.21);
  cmd.add_option("--save-views", args.save_views,
                 "write the rendered views (PNG) and views.csv to this folder");
}

namespace {
std::string UtcNowString() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}
}  // namespace

Expected<void> RunSimCalibration(const SimCalibrationArgs& args, const GlobalOptions& globals) {
  auto config = LoadFloornavConfig(globals);
  if (!config) return tl::unexpected(config.error());
  auto world = sim::LoadWorld(args.world);
  if (!world) return tl::unexpected(world.error());
  SimCalibrationOptions options;
  options.square_side_m = args.square_m;
  options.date = UtcNowString();
  auto result = CalibrateInSimulator(*world, config->sim, config->camera, options);
  if (!result) return tl::unexpected(result.error());
  if (!args.save_views.empty()) {
    if (auto ok = EnsureDirectory(args.save_views); !ok) return ok;
    std::string csv = "image,x_m,y_m,yaw_rad\n";
    for (std::size_t i = 0; i < result->images.size(); ++i) {
      const std::string name = fmt::format("view{:02d}.png", i);
      const auto path = (std::filesystem::path(args.save_views) / name).string();
      if (auto ok = WriteImageAtomic(path, result->images[i]); !ok) return ok;
      const Pose2& p = result->odometry[i];
      csv += fmt::format("{},{:.6f},{:.6f},{:.6f}\n", name, p.x, p.y, p.yaw_rad);
    }
    if (auto ok =
            WriteFileAtomic((std::filesystem::path(args.save_views) / "views.csv").string(), csv);
        !ok)
      return ok;
  }
  if (auto ok = camera::SaveCameraFile(args.output, result->file, config->camera.file); !ok) {
    return ok;
  }
  const TruthCheck& t = result->truth;
  if (globals.json) {
    nlohmann::json j = {{"output", args.output},
                        {"world", args.world},
                        {"views", result->images.size()},
                        {"camera", camera::CameraFileJson(result->file)},
                        {"phase1", camera::Phase1Json(result->phase1)},
                        {"phase2", camera::Phase2Json(result->phase2)},
                        {"truth_check",
                         {{"median_error_m", t.median_error_m},
                          {"max_error_m", t.max_error_m},
                          {"points", t.points},
                          {"alpha_error_deg", t.alpha_error_deg},
                          {"dx_error_mm", t.dx_error_mm},
                          {"dy_error_mm", t.dy_error_mm}}}};
    std::puts(JsonText(j, 2).c_str());
  } else {
    std::printf("%zu views of the square\n", result->images.size());
    std::fputs(camera::Phase1Text(result->phase1).c_str(), stdout);
    std::fputs(camera::Phase2Text(result->phase2).c_str(), stdout);
    std::printf(
        "against the true camera: floor points to 3 m: median %.1f mm, max %.1f mm; alpha %+.3f "
        "deg, dx %+.1f mm, dy %+.1f mm\n",
        1000 * t.median_error_m, 1000 * t.max_error_m, t.alpha_error_deg, t.dx_error_mm,
        t.dy_error_mm);
    std::printf("wrote %s\n", args.output.c_str());
  }
  return {};
}

}  // namespace floornav::app
