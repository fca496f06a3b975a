#include "floornav/eval/sim_calibration.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "floornav/camera/procedure.h"
#include "floornav/sim/camera_model.h"

namespace floornav::eval {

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

// The square on the floor ahead of the start pose; if the first view cannot see all of it,
// moved further (up to 5 tries), as a user would.
Expected<sim::FloorSquare> PlaceSquare(const sim::World& world,
                                       const sim::SimulatorOptions& sim_options,
                                       const camera::CameraOptions& camera_options,
                                       const SimCalibrationOptions& options,
                                       const camera::TargetDescription& target, Pose2 start) {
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
  return square;
}

// Drives the view sequence and keeps the views that show the whole square (images, odometry,
// detections in `result`); returns the true pose at the first kept view. The sequence: at each
// stop along a straight line backwards, a view straight ahead, views turned in place each way,
// and (before the next straight move) a view turned back. Consecutive views are then separated
// by either a turn in place or a straight move: the motions whose odometry stays accurate
// (phase 2 takes the headings from the camera).
Expected<Pose2> CaptureViews(sim::Simulator& sim, const camera::CameraOptions& camera_options,
                             const SimCalibrationOptions& options,
                             const camera::TargetDescription& target,
                             SimCalibrationResult& result) {
  Pose2 true_pose0;
  auto origin = Odom(sim);
  if (!origin) return tl::unexpected(origin.error());
  const Pose2 T_odom_start = *origin;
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
  return true_pose0;
}

// Phase 1 on the (undistorted) detections, phase 2 on them and the odometry; fills the result's
// phases and camera file.
Expected<void> FitCamera(const sim::SimulatorOptions& sim_options,
                         const camera::CameraOptions& camera_options,
                         const SimCalibrationOptions& options,
                         const camera::TargetDescription& target,
                         const std::optional<camera::LensModel>& lens,
                         SimCalibrationResult& result) {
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
  return {};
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
  auto square = PlaceSquare(world, sim_options, camera_options, options, target, start);
  if (!square) return tl::unexpected(square.error());
  world.floor_squares.push_back(*square);
  sim::Simulator sim(world, sim_options);
  SimCalibrationResult result;
  auto true_pose0 = CaptureViews(sim, camera_options, options, target, result);
  if (!true_pose0) return tl::unexpected(true_pose0.error());
  if (result.images.size() < 3) {
    return MakeError(ErrorCode::kIllPosed,
                     "calibrate sim: only {} views showed the whole square (3 or more needed)",
                     result.images.size());
  }
  if (auto ok = FitCamera(sim_options, camera_options, options, target, lens, result); !ok)
    return tl::unexpected(ok.error());
  result.truth = CheckAgainstTruth(result.file.camera, sim.TrueCamera(), *true_pose0, *square,
                                   result.detections[0]);
  return result;
}

}  // namespace floornav::eval
