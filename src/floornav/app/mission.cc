#include "floornav/app/mission.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <functional>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <random>
#include <thread>
#include <tuple>

#include "floornav/camera/camera_file.h"
#include "floornav/core/config.h"
#include "floornav/core/file_util.h"
#include "floornav/core/progress.h"
#include "floornav/mapping/map_image.h"
#include "floornav/mapping/map_io.h"
#include "floornav/nav/navigator.h"
#include "floornav/planning/planner.h"
#include "floornav/robot/byte_link.h"
#include "floornav/robot/camera_sources.h"
#include "floornav/robot/p2os_robot.h"
#include "floornav/sim/p2os_sim_robot.h"
#include "floornav/sim/simulator.h"
#include "floornav/sim/world.h"
#if __has_include("floornav/app/sim_calibration.h")
#include "floornav/app/run_recorder.h"
#include "floornav/app/sim_calibration.h"
#include "floornav/camera/procedure.h"
#define FLOORNAV_MISSION_HAS_SIM_CALIBRATION 1
#endif

namespace floornav::app {

namespace {

using nlohmann::json;

// A goal counts as reached when the navigator says so and the robot truly stands this close.
constexpr double kReachedToleranceM = 0.5;

json PointJson(Point2 p) { return json::array({p.x, p.y}); }
template <class T>
json OptionalJson(const std::optional<T>& v) {
  return v ? json(*v) : json(nullptr);
}
json FiniteOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Ground truth for one world: the true map and a planner on it with the navigator's robot.
struct Truth {
  mapping::OccupancyGrid grid;
  planning::VisibilityPlanner planner;
  // ROS map worlds: the map itself; goals must be free there (not in its unknown parts, which
  // the simulator renders as floor).
  std::optional<mapping::OccupancyGrid> source_map;

  bool Free(Point2 p) const {
    if (grid.StateAt(p) != mapping::CellState::kFree) return false;
    return !source_map || source_map->StateAt(p) == mapping::CellState::kFree;
  }

  static Expected<Truth> Make(const sim::World& world, const nav::NavigatorOptions& nav,
                              double resolution_m) {
    Truth t{sim::RasterizeWorld(world, resolution_m), planning::VisibilityPlanner([&] {
              planning::PlannerOptions p = nav.planning;
              p.robot_width_m = nav.robot_width_m;
              p.safety_margin_m = nav.safety_margin_m;
              p.unknown = "obstacle";
              p.goal_in_obstacle = "reject";
              return p;
            }()),
            std::nullopt};
    if (auto ok = t.planner.SetMap(t.grid); !ok) return tl::unexpected(ok.error());
    if (world.grid_walls) t.source_map = world.grid_walls->grid;
    return t;
  }

  // A goal the operator gave: inside the world, on floor the robot can stand on, and (when
  // `from` is given) reachable from there. kGoalBlocked / kNoPath name the goal and the reason.
  Expected<void> CheckGoal(Point2 goal, const char* which, std::optional<Point2> from) const {
    const auto& g = grid.geometry();
    const Point2 lo = g.origin,
                 hi = g.origin + Point2{g.width * g.resolution_m, g.height * g.resolution_m};
    if (goal.x < lo.x || goal.y < lo.y || goal.x >= hi.x || goal.y >= hi.y)
      return MakeError(
          ErrorCode::kGoalBlocked,
          "{} ({:.2f}, {:.2f}) is outside the world ({:.1f}..{:.1f}, {:.1f}..{:.1f} m)", which,
          goal.x, goal.y, lo.x, hi.x, lo.y, hi.y);
    if (!Free(goal))
      return MakeError(ErrorCode::kGoalBlocked,
                       "{} ({:.2f}, {:.2f}) lies inside a wall or an obstacle of the world", which,
                       goal.x, goal.y);
    if (planner.CSpace().IsBlocked(goal))
      return MakeError(ErrorCode::kGoalBlocked,
                       "{} ({:.2f}, {:.2f}) is too close to an obstacle for the robot to stand "
                       "there (it needs {:.2f} m clearance)",
                       which, goal.x, goal.y,
                       planner.options().robot_width_m / 2 + planner.options().safety_margin_m);
    if (from && !Shortest(*from, goal))
      return MakeError(ErrorCode::kNoPath,
                       "{} ({:.2f}, {:.2f}) cannot be reached from ({:.2f}, "
                       "{:.2f}) in the world (use --explore to map what can be reached)",
                       which, goal.x, goal.y, from->x, from->y);
    return {};
  }

  std::optional<double> Shortest(Point2 a, Point2 b) const {
    auto r = planner.Plan(a, b);
    if (!r) return std::nullopt;
    return r->path.length_m + (r->start_escaped ? Distance(a, r->start_used) : 0.0);
  }

  // The nearest point within max_m of `from` where the robot can stand (C-space free) and
  // `accept` holds, nearest first on a ring search of grid cells; nullopt when there is none.
  std::optional<Point2> NearestOpen(Point2 from, double max_m,
                                    const std::function<bool(Point2)>& accept) const {
    const double step = grid.geometry().resolution_m;
    for (double r = step; r <= max_m; r += step) {
      const int n = std::max(8, static_cast<int>(2 * kPi * r / step));
      for (int i = 0; i < n; ++i) {
        const double a = 2 * kPi * i / n;
        const Point2 p = from + r * Point2{std::cos(a), std::sin(a)};
        if (Free(p) && !planner.CSpace().IsBlocked(p) && accept(p)) return p;
      }
    }
    return std::nullopt;
  }

  // A random point the robot can stand on (C-space free) and reach from `from`, between the
  // distances; nullopt after many tries.
  std::optional<Point2> RandomReachable(std::mt19937_64& rng, Point2 from, double min_m,
                                        double max_m, int tries = 4000) const {
    const auto& g = grid.geometry();
    std::uniform_int_distribution<int> ux(0, std::max(0, g.width - 1));
    std::uniform_int_distribution<int> uy(0, std::max(0, g.height - 1));
    for (int i = 0; i < tries; ++i) {
      const Point2 p = g.CellCenter({ux(rng), uy(rng)});
      const double d = Distance(p, from);
      if (d < min_m || d > max_m) continue;
      if (!Free(p)) continue;
      if (planner.CSpace().IsBlocked(p)) continue;
      // Keep goals away from the C-space border so the goal tolerance circle is free too.
      bool clear = true;
      for (double a = 0; a < 2 * kPi && clear; a += kPi / 4)
        if (planner.CSpace().IsBlocked(p + 0.15 * Point2{std::cos(a), std::sin(a)})) clear = false;
      if (!clear) continue;
      if (Shortest(from, p)) return p;
    }
    return std::nullopt;
  }
};

struct TrajectoryRow {
  double time_s;
  std::string phase;
  Pose2 true_pose;
  Pose2 estimated;
  nav::VelocityCommand command;
  nav::Mode mode;
  // The pose corrections of this cycle's camera frame (none: no frame, or not tried): the pose
  // tracker's and the floor odometry's yaw change, NaN when refused or not run.
  double track_yaw_correction = NAN;
  double floor_yaw_correction = NAN;
  double wall_yaw_correction = NAN;
  std::string floor_refusal = {};  // why the floor odometry refused this cycle's frame (or "")
  std::string status = {};         // the navigator's status line, when it changed this cycle
};

// The simulator, the robot base (direct or through the P2OS driver) and the navigator.
class Rig {
 public:
  static Expected<std::unique_ptr<Rig>> Create(const sim::World& world,
                                               const FloornavConfig& config,
                                               const nav::NavigatorOptions& nav_options,
                                               const camera::FloorCamera& camera,
                                               const std::string& robot_kind,
                                               double control_period_s, int frame_every) {
    auto rig = std::unique_ptr<Rig>(new Rig());
    if (auto ok = sim::Validate(config.sim); !ok)
      return tl::unexpected(Annotate(ok.error(), "sim options"));
    rig->sim_ = std::make_unique<sim::Simulator>(world, config.sim);
    rig->period_ = FromSeconds(control_period_s);
    rig->frame_every_ = std::max(1, frame_every);
    rig->base_ = rig->sim_.get();
    if (robot_kind == "p2os-sim") {
      Rig* r = rig.get();
      auto robot = sim::P2osSimRobot::Create(*rig->sim_, rig->clock_, [r] {
        r->sim_->Step(FromSeconds(0.01));
        r->clock_.Set(r->sim_->Now());
      });
      if (!robot) return tl::unexpected(Annotate(robot.error(), "p2os-sim"));
      rig->p2os_ = std::move(*robot);
      rig->base_ = rig->p2os_.get();
    } else if (robot_kind != "sim") {
      return MakeError(ErrorCode::kUnsupported,
                       "--robot {}: a simulated mission runs on 'sim' or 'p2os-sim'", robot_kind);
    }
    rig->nav_ = std::make_unique<nav::Navigator>(camera, nav_options, rig->base_->SonarLayout());
    return rig;
  }

  // One control cycle: read sensors, run the navigator, command the base, step the world.
  // `turn_radps`: the robot turns in place at this rate instead of the navigator's command (a
  // look around at a goal; the navigator keeps mapping and tracking what it sees).
  void Cycle(const std::string& phase, std::optional<double> turn_radps = std::nullopt) {
    nav::SensorInputs in;
    in.now = sim_->Now();
    // The estimate this cycle makes is of this instant: the row pairs it with this true pose.
    true_pose_at_estimate_ = sim_->TruePose();
    const double sensed_s = sim_->TimeS();
    if (auto odom = base_->ReadOdometry()) {
      in.odometry = *odom;
      last_odom_ = *odom;
    } else {
      in.odometry = last_odom_;
    }
    if (auto sonar = base_->ReadSonar()) in.sonar = *sonar;
    if (cycle_ % frame_every_ == 0) {
      if (auto frame = sim_->Capture()) in.frame = std::move(*frame);
    }
    const auto t0 = std::chrono::steady_clock::now();
    nav::VelocityCommand cmd = nav_->Update(in);
    cycle_ms_.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    if (turn_radps) cmd = {0.0, *turn_radps};
    (void)base_->SetVelocity(cmd.linear_mps, cmd.angular_radps);
    if (recorder_ && in.frame) Record(in, cmd);
    sim_->Step(period_);
    clock_.Set(sim_->Now());
    if (p2os_) (void)p2os_->Pump();
    const nav::NavigatorState s = nav_->State();
    TrajectoryRow row{sensed_s, phase, true_pose_at_estimate_, s.T_map_base, cmd, s.mode};
    if (s.timings.track_accepted > last_timings_.track_accepted)
      row.track_yaw_correction = s.last_track.correction_yaw_rad;
    if (s.timings.floor_odometry_accepted > last_timings_.floor_odometry_accepted)
      row.floor_yaw_correction = s.last_floor_motion.yaw_correction_rad;
    else if (s.timings.frames > last_timings_.frames && nav_->options().floor_odometry.enabled)
      row.floor_refusal = s.last_floor_motion.reason;
    if (s.timings.wall_heading_corrections > last_timings_.wall_heading_corrections)
      row.wall_yaw_correction = s.last_wall_heading.correction_rad;
    last_timings_ = s.timings;
    if (s.status_text != last_status_) row.status = last_status_ = s.status_text;
    rows_.push_back(row);
    ++cycle_;
  }

  // Tells the navigator the robot's true pose, bound to the odometry of this same instant. The
  // last cycle's reading is one step old: a robot still turning would start with that step's
  // rotation as a heading error (6 degrees at the 1 rad/s turn rate). The odometry is the
  // robot's, the one every cycle gives the navigator (the P2OS driver's behind p2os-sim).
  void StartNavigatorOnTheTruth() {
    if (auto odom = base_->ReadOdometry()) last_odom_ = *odom;
    nav_->Update({sim_->Now(), last_odom_, std::nullopt, std::nullopt});
    true_pose_at_estimate_ = sim_->TruePose();
    nav_->SetPose(true_pose_at_estimate_);
  }

  // A fresh navigator (empty map) that knows the robot's true pose.
  void ResetNavigator(const camera::FloorCamera& camera, const nav::NavigatorOptions& options) {
    nav_ = std::make_unique<nav::Navigator>(camera, options, base_->SonarLayout());
    last_timings_ = {};
    last_status_.clear();
    StartNavigatorOnTheTruth();
  }

  // Records every camera frame of the cycles to come in DIR (RunRecorder).
  Expected<void> StartRecording(const std::string& dir, const FloornavConfig& config) {
    sim::RecordingHeader header;
    header.source = p2os_ ? "sim (p2os-sim robot)" : "sim";
    header.world = sim_->world().name;
    header.camera = sim_->TrueCamera();
    header.camera_options_yaml = config::DumpYaml(config.sim.camera);
    for (const auto& t : base_->SonarLayout()) header.sonar_poses.push_back(t.T_base_sonar);
    header.sonar_max_range_m = config.sim.sonar.max_range_m;
    auto recorder = RunRecorder::Create(dir, header);
    if (!recorder) return tl::unexpected(recorder.error());
    recorder_ = std::make_unique<RunRecorder>(std::move(*recorder));
    return {};
  }
  // Closes the recording; the first write error of the run, if any. Returns the frame count.
  Expected<int> FinishRecording() {
    if (!recorder_)
      return record_status_ ? Expected<int>(0) : tl::unexpected(record_status_.error());
    if (auto ok = recorder_->Close(); !ok) return tl::unexpected(ok.error());
    const int frames = recorder_->frames();
    recorder_.reset();
    if (!record_status_) return tl::unexpected(record_status_.error());
    return frames;
  }

  sim::Simulator& sim() { return *sim_; }
  nav::Navigator& nav() { return *nav_; }
  const std::vector<TrajectoryRow>& rows() const { return rows_; }
  // The true pose at the instant the navigator's current estimate is of (the last cycle's
  // sensing; the world has moved one step since): what estimate errors are measured against.
  const Pose2& TruePoseAtEstimate() const { return true_pose_at_estimate_; }
  const std::vector<double>& cycle_ms() const { return cycle_ms_; }
  double period_s() const { return ToSeconds(period_); }

 private:
  Rig() = default;

  void Record(const nav::SensorInputs& in, nav::VelocityCommand cmd) {
    auto ok = recorder_->Add(ToSeconds(in.now), *in.frame, in.odometry, in.sonar, cmd,
                             SimTruth{sim_->TruePose(), sim_->CollisionCount()});
    if (!ok) {  // a full disk must not stop the robot: the run goes on, the report says why
      record_status_ = ok;
      (void)recorder_->Close();
      recorder_.reset();
    }
  }

  std::unique_ptr<sim::Simulator> sim_;
  ManualClock clock_;
  std::unique_ptr<sim::P2osSimRobot> p2os_;
  robot::RobotBase* base_ = nullptr;
  std::unique_ptr<nav::Navigator> nav_;
  robot::Odometry last_odom_;
  Pose2 true_pose_at_estimate_;
  Duration period_{};
  int frame_every_ = 2;
  long cycle_ = 0;
  std::vector<TrajectoryRow> rows_;
  // The navigator's counters after the last cycle: which corrections the next cycle made.
  nav::NavigatorTimings last_timings_;
  std::string last_status_;
  std::vector<double> cycle_ms_;
  std::unique_ptr<RunRecorder> recorder_;
  Expected<void> record_status_{};
};

bool Finished(nav::Mode m) {
  return m == nav::Mode::kReached || m == nav::Mode::kFailed || m == nav::Mode::kIdle;
}

// The counters at the start of a phase; Finish fills the figures every phase reports (mode,
// collisions, time, distance, final pose error, navigator counters, map accuracy).
struct PhaseStart {
  int collisions = 0;
  double time_s = 0.0;
  double distance_m = 0.0;
  nav::NavigatorTimings timings;

  static PhaseStart Begin(Rig& rig, const std::string& name, PhaseReport& report) {
    report.name = name;
    report.start = rig.sim().TruePose().translation();
    return {rig.sim().CollisionCount(), rig.sim().TimeS(), rig.sim().DistanceTravelledM(),
            rig.nav().State().timings};
  }

  void Finish(Rig& rig, const Truth& truth, PhaseReport& report) const {
    sim::Simulator& sim = rig.sim();
    const nav::NavigatorState s = rig.nav().State();
    report.mode = std::string(nav::ToString(s.mode));
    report.collisions = sim.CollisionCount() - collisions;
    report.time_s = sim.TimeS() - time_s;
    report.distance_m = sim.DistanceTravelledM() - distance_m;
    const Pose2 truth_pose = rig.TruePoseAtEstimate();
    report.final_position_error_m = Distance(s.T_map_base.translation(), truth_pose.translation());
    report.final_yaw_error_rad =
        std::abs(AngleDifference(s.T_map_base.yaw_rad, truth_pose.yaw_rad));
    report.replans = s.timings.replans - timings.replans;
    report.sonar_stops = s.timings.sonar_stops - timings.sonar_stops;
    report.give_ways = s.timings.give_ways - timings.give_ways;
    report.sonar_obstacles = s.timings.sonar_obstacles - timings.sonar_obstacles;
    report.stalls = s.timings.stalls - timings.stalls;
    report.recoveries = s.timings.recoveries - timings.recoveries;
    report.relocalizations = s.timings.relocalizations - timings.relocalizations;
    report.map = nav::CompareMaps(rig.nav().Map().ToOccupancyGrid(), truth.grid);
  }
};

// Drives until the navigator finishes or the timeout; fills the common phase figures.
void RunPhase(Rig& rig, const std::string& name, double timeout_s, Progress* progress,
              long* progress_done, PhaseReport& report, const Truth& truth) {
  sim::Simulator& sim = rig.sim();
  const PhaseStart begin = PhaseStart::Begin(rig, name, report);
  const double t0 = begin.time_s;
  bool was_localized = rig.nav().State().localized;
  while (sim.TimeS() - t0 < timeout_s) {
    rig.Cycle(name);
    const nav::NavigatorState s = rig.nav().State();
    if (!was_localized && s.localized) {
      report.localization_time_s = sim.TimeS() - t0;
      const Pose2 truth_pose = rig.TruePoseAtEstimate();
      report.localization_error_m = Distance(s.T_map_base.translation(), truth_pose.translation());
      report.localization_yaw_error_rad =
          std::abs(AngleDifference(s.T_map_base.yaw_rad, truth_pose.yaw_rad));
    }
    was_localized = s.localized;
    if (progress) {
      ++*progress_done;
      if (*progress_done % 10 == 0)
        progress->Update(*progress_done, fmt::format("{}: {}", name, s.status_text));
    }
    if (Finished(s.mode)) break;
  }
  begin.Finish(rig, truth, report);
  const nav::NavigatorState s = rig.nav().State();
  report.status = s.status_text;
  report.reached = s.mode == nav::Mode::kReached;
  if (!Finished(s.mode))
    report.status = fmt::format("timed out after {:.0f} s: {}", timeout_s, s.status_text);
  if (report.goal) {
    report.goal_error_m = Distance(sim.TruePose().translation(), *report.goal);
    if (report.reached && report.goal_error_m >= kReachedToleranceM) {
      report.reached = false;
      report.status = fmt::format(
          "the navigator says reached, but the robot truly stands {:.2f} m from the goal",
          report.goal_error_m);
    }
    report.shortest_path_m = truth.Shortest(report.start, *report.goal);
    if (report.shortest_path_m && *report.shortest_path_m > 0.05 && report.reached)
      report.path_ratio = report.distance_m / *report.shortest_path_m;
  }
}

// The camera: a file, the simulated calibration procedure, or (said in the report) the exact
// simulated camera.
Expected<camera::FloorCamera> ObtainCamera(const MissionOptions& options,
                                           const FloornavConfig& config, const sim::World& world,
                                           MissionReport& report) {
  (void)world;
  if (options.camera_file) {
    auto file = camera::LoadCameraFile(*options.camera_file, config.camera.file);
    if (!file) return tl::unexpected(file.error());
    report.camera_source = "camera file " + *options.camera_file;
    if (!file->has_floor_to_base)
      report.notes.push_back("the camera file has no floor-to-robot calibration (phase 2)");
    return file->camera;
  }
#ifdef FLOORNAV_MISSION_HAS_SIM_CALIBRATION
  {
    // The procedure runs in its own copy of the world with the square on the floor.
    auto calibration =
        CalibrateInSimulator(world, config.sim, config.camera, SimCalibrationOptions{});
    if (calibration) {
      report.camera_source = "calibrated in the simulator with the 0.21 m square (phase 1 + 2)";
      report.calibration = {{"method", "sim square"},
                            {"views", calibration->images.size()},
                            {"phase1", camera::Phase1Json(calibration->phase1)},
                            {"phase2", camera::Phase2Json(calibration->phase2)},
                            {"against_true_camera",
                             {{"median_floor_error_m", calibration->truth.median_error_m},
                              {"max_floor_error_m", calibration->truth.max_error_m},
                              {"alpha_error_deg", calibration->truth.alpha_error_deg},
                              {"dx_error_mm", calibration->truth.dx_error_mm},
                              {"dy_error_mm", calibration->truth.dy_error_mm}}}};
      const auto& check = calibration->truth;
      if (check.median_error_m <= options.max_calibration_error_m &&
          std::abs(check.alpha_error_deg) <= options.max_calibration_alpha_error_deg)
        return calibration->file.camera;
      report.notes.push_back(fmt::format(
          "the simulated calibration was rejected against the true camera (median floor error "
          "{:.3f} m, alpha error {:.1f} deg; limits {:.3f} m, {:.1f} deg): the mission used the "
          "exact simulated camera instead",
          check.median_error_m, check.alpha_error_deg, options.max_calibration_error_m,
          options.max_calibration_alpha_error_deg));
      report.calibration["used"] = false;
    } else {
      report.notes.push_back("calibration in the simulator failed (" + calibration.error().message +
                             "): the mission used the exact simulated camera instead");
      report.calibration = {{"method", "failed"}, {"error", calibration.error().message}};
    }
  }
#else
  report.notes.push_back(
      "calibration in the simulator is not available in this build: the mission used the exact "
      "simulated camera instead of calibrating with the square");
  report.calibration = json{{"method", "none"}};
#endif
  report.camera_source = "exact simulated camera (sim::TrueFloorCamera)";
  return sim::TrueFloorCamera(config.sim.camera);
}

// What the robot would see from p by turning in place (rays in the TRUE map out to range_m),
// and how much of it the built map knows: the walls the rays hit that the built map has as
// obstacles (within tolerance_m, the built map is not exact) and the free cells they cross
// that it has as free. A place whose surroundings are mostly unknown to the built map cannot be
// recognised there, whatever the matcher.
struct MappedCoverage {
  int rays = 0;
  int wall_rays = 0;   // rays that hit a wall within range
  double walls = 0.0;  // fraction of those walls known as obstacles
  double free = 0.0;   // fraction of the crossed free cells known as free
};

MappedCoverage CoverageFrom(const Truth& truth, const mapping::OccupancyGrid& built, Point2 p,
                            double range_m, double tolerance_m = 0.2) {
  MappedCoverage c;
  const double step = truth.grid.resolution_m();
  int walls_known = 0, free_total = 0, free_known = 0;
  constexpr int kRays = 72;
  for (int k = 0; k < kRays; ++k) {
    const double a = 2 * kPi * k / kRays;
    const Point2 dir{std::cos(a), std::sin(a)};
    const Point2 side{-dir.y, dir.x};
    ++c.rays;
    for (double t = 0.3; t <= range_m; t += step) {
      const Point2 q = p + t * dir;
      const mapping::CellState s = truth.grid.StateAt(q);
      if (s == mapping::CellState::kOccupied) {
        ++c.wall_rays;
        bool known = false;
        for (double u = -tolerance_m; u <= tolerance_m + 1e-9 && !known; u += 0.05)
          for (double v = -tolerance_m; v <= tolerance_m + 1e-9 && !known; v += 0.05)
            known = built.StateAt(q + u * dir + v * side) == mapping::CellState::kOccupied;
        if (known) ++walls_known;
        break;
      }
      if (s != mapping::CellState::kFree) break;
      ++free_total;
      if (built.StateAt(q) == mapping::CellState::kFree) ++free_known;
    }
  }
  c.walls = c.wall_rays > 0 ? static_cast<double>(walls_known) / c.wall_rays : 0.0;
  c.free = free_total > 0 ? static_cast<double>(free_known) / free_total : 0.0;
  return c;
}

bool NearPersonLoop(const sim::World& world, Point2 p, double clearance_m) {
  for (const auto& person : world.people) {
    const auto& w = person.waypoints;
    for (std::size_t k = 0; k < w.size(); ++k) {
      const Point2 a = w[k], b = w[(k + 1) % w.size()];
      const Point2 d = b - a;
      const double len2 = SquaredNorm(d);
      const double t = len2 > 0 ? std::clamp(Dot(p - a, d) / len2, 0.0, 1.0) : 0.0;
      if (Distance(p, a + t * d) < person.radius_m + clearance_m) return true;
    }
  }
  return false;
}

// Where the robot is carried: free and clear in the true map, away from the walking people's
// loops (a robot turning in place there would be walked into), at least 1-3 m from where it
// stands, and a place the built map knows: most of what the robot will see there by turning
// in place (walls and floor within the mapping range) is in the built map, with enough walls
// in range to be recognised. Of the places that qualify, the best known one is chosen (the
// farthest distance tier first). nullopt when no place qualifies.
struct KidnapChoice {
  Pose2 pose;
  MappedCoverage coverage;
};
std::optional<KidnapChoice> PickKidnapPose(std::mt19937_64& rng, const Truth& truth,
                                           const mapping::OccupancyGrid& built, Point2 from,
                                           sim::Simulator& sim, double range_m) {
  const auto& g = truth.grid.geometry();
  std::uniform_int_distribution<int> ux(0, std::max(0, g.width - 1));
  std::uniform_int_distribution<int> uy(0, std::max(0, g.height - 1));
  std::uniform_real_distribution<double> uyaw(-kPi, kPi);
  constexpr double kMinWallCoverage = 0.7, kMinFreeCoverage = 0.7;
  constexpr double kMinWallRays = 0.4;  // of the rays hit a wall within range
  for (double min_d : {3.0, 2.0, 1.0}) {
    std::optional<KidnapChoice> best;
    double best_score = -1.0;
    int examined = 0;
    for (int i = 0; i < 20000 && examined < 300; ++i) {
      const Point2 p = g.CellCenter({ux(rng), uy(rng)});
      if (Distance(p, from) < min_d) continue;
      if (!truth.Free(p)) continue;
      if (truth.planner.CSpace().IsBlocked(p)) continue;
      if (built.StateAt(p) != mapping::CellState::kFree) continue;
      if (NearPersonLoop(sim.world(), p, 0.9)) continue;
      const Pose2 pose{p.x, p.y, uyaw(rng)};
      if (sim.FootprintCollides(pose)) continue;
      ++examined;
      const MappedCoverage c = CoverageFrom(truth, built, p, range_m);
      if (c.wall_rays < kMinWallRays * c.rays) continue;
      if (c.walls < kMinWallCoverage || c.free < kMinFreeCoverage) continue;
      const double score = std::min(c.walls, c.free);
      if (score > best_score) {
        best_score = score;
        best = KidnapChoice{pose, c};
      }
    }
    if (best) return best;
  }
  return std::nullopt;
}

// The next frontier to drive towards: frontier cells of the navigator's map (its own map, not
// the truth: free cells next to unknown ones, where the floor was seen but the walls beyond the
// mapping range were not) within survey_radius_m of `centre` and in its line of sight (the room
// it stands in), away from the targets already driven to; the one with the most frontier cells
// around it, less 3 cells per metre to drive. nullopt when no cluster of min_cells is left.
std::optional<Point2> NextSurveyTarget(const mapping::OccupancyGrid& map, Point2 centre,
                                       Point2 robot, double survey_radius_m,
                                       const std::vector<Point2>& visited, int min_cells) {
  using mapping::CellState;
  const auto& g = map.geometry();
  const auto state = [&](int x, int y) {
    return g.Contains({x, y}) ? map.at(x, y) : CellState::kUnknown;
  };
  const auto line_of_sight = [&](Point2 a, Point2 b) {
    const double d = Distance(a, b);
    const double step = g.resolution_m;
    for (double t = step; t < d - step; t += step)
      if (map.StateAt(a + (b - a) * (t / d)) == CellState::kOccupied) return false;
    return true;
  };
  std::vector<Point2> frontier;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      if (map.at(x, y) != CellState::kFree) continue;
      const Point2 p = g.CellCenter({x, y});
      if (Distance(p, centre) > survey_radius_m) continue;
      if (state(x + 1, y) != CellState::kUnknown && state(x - 1, y) != CellState::kUnknown &&
          state(x, y + 1) != CellState::kUnknown && state(x, y - 1) != CellState::kUnknown)
        continue;
      bool done = false;
      for (Point2 v : visited) done = done || Distance(v, p) < 1.5;
      if (!done && line_of_sight(centre, p)) frontier.push_back(p);
    }
  std::optional<Point2> best;
  double best_score = -1e9;
  for (Point2 f : frontier) {
    int cells = 0;
    for (Point2 q : frontier) cells += Distance(f, q) < 1.0;
    if (cells < min_cells) continue;
    const double score = cells - 3.0 * Distance(f, robot);
    if (score > best_score) {
      best_score = score;
      best = f;
    }
  }
  return best;
}

// The survey before the kidnapping: from the first goal, the robot drives (the navigator plans
// and follows on its own map) towards NextSurveyTarget until it is within 1.2 m of it (the
// camera looks at the unmapped walls behind it on the way), then towards the next one, within
// options.survey_s. No turning in place (the pose tracker drifts in heading while the robot
// turns on the spot). Returns the number of targets driven to.
int SurveyRoom(Rig& r, const MissionOptions& options, const Truth& truth, Progress* progress,
               long* done, PhaseReport& report) {
  sim::Simulator& sim = r.sim();
  const PhaseStart begin = PhaseStart::Begin(r, "survey", report);
  const double t0 = begin.time_s;
  const Point2 centre = r.nav().State().T_map_base.translation();
  const auto left = [&] { return options.survey_s - (sim.TimeS() - t0); };
  const auto cycle = [&] {
    r.Cycle("survey");
    if (progress && ++*done % 10 == 0)
      progress->Update(*done, "survey: " + r.nav().State().status_text);
  };
  std::vector<Point2> visited;
  while (left() > 3.0) {
    const Point2 robot = r.nav().State().T_map_base.translation();
    const auto target = NextSurveyTarget(r.nav().MapSnapshot(), centre, robot, 5.0, visited, 12);
    if (!target) break;
    visited.push_back(*target);
    if (!r.nav().SetGoal(*target)) continue;
    const double start = sim.TimeS();
    while (left() > 0 && sim.TimeS() - start < 25.0 && !Finished(r.nav().State().mode) &&
           Distance(r.nav().State().T_map_base.translation(), *target) > 1.2)
      cycle();
    r.nav().Cancel();
  }
  r.nav().Cancel();
  for (int i = 0; i < 10; ++i) cycle();  // stop
  begin.Finish(r, truth, report);
  report.status = fmt::format("surveyed towards {} frontiers", visited.size());
  return static_cast<int>(visited.size());
}

// The disc map pictures draw the robot as: the simulated robot's (the robot model's) footprint.
double PictureRadiusM(const sim::Simulator& sim) {
  const sim::DiffDriveOptions& d = sim.options().drive;
  return robot::BoundingRadiusM(
      {d.footprint_front_m, d.footprint_rear_m, d.footprint_half_width_m});
}

cv::Mat DrawMissionMap(const mapping::OccupancyGrid& grid, const std::vector<TrajectoryRow>& rows,
                       const std::vector<std::vector<Point2>>& paths,
                       const std::vector<Point2>& goals, const Pose2& robot,
                       double robot_radius_m) {
  mapping::MapDrawing d;
  d.robot_radius_m = robot_radius_m;
  for (const auto& r : rows) {
    if (d.true_trajectory.empty() ||
        Distance(d.true_trajectory.back().translation(), r.true_pose.translation()) > 0.05)
      d.true_trajectory.push_back(r.true_pose);
  }
  // The estimated trajectory, broken where the robot was kidnapped (not localized yet).
  for (const auto& r : rows) {
    if (r.mode == nav::Mode::kLocalizing) continue;
    if (d.estimated_trajectory.empty() ||
        Distance(d.estimated_trajectory.back().translation(), r.estimated.translation()) > 0.05)
      d.estimated_trajectory.push_back(r.estimated);
  }
  d.goals = goals;
  d.robot = robot;
  const int cells = std::max(grid.width(), grid.height());
  d.scale = std::clamp(1600 / std::max(1, cells), 1, 4);
  if (!paths.empty()) d.path = paths.back();
  cv::Mat image = mapping::RenderMapImage(grid, d);
  // Earlier phases' planned paths in a lighter blue.
  for (std::size_t i = 0; i + 1 < paths.size(); ++i) {
    std::vector<cv::Point> pts;
    for (Point2 p : paths[i]) {
      const Point2 q = mapping::MapToImagePixel(grid.geometry(), d.scale, p);
      pts.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
    }
    if (pts.size() >= 2)
      cv::polylines(image, pts, false, cv::Scalar(230, 160, 60), std::max(1, d.scale / 2),
                    cv::LINE_AA);
  }
  return image;
}

// A CSV field: quoted (with doubled quotes) when it holds a comma, a quote or a line break.
std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string TrajectoryCsv(const std::vector<TrajectoryRow>& rows) {
  std::string out =
      "time_s,phase,true_x,true_y,true_yaw,est_x,est_y,est_yaw,cmd_linear_mps,cmd_angular_radps,"
      "mode,track_yaw_correction,floor_yaw_correction,wall_yaw_correction,floor_refusal,status\n";
  auto correction = [](double v) { return std::isfinite(v) ? fmt::format("{:.5f}", v) : ""; };
  for (const auto& r : rows) {
    out += fmt::format(
        "{:.2f},{},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.3f},{:.3f},{},{},{},{},{},{}\n",
        r.time_s, r.phase, r.true_pose.x, r.true_pose.y, r.true_pose.yaw_rad, r.estimated.x,
        r.estimated.y, r.estimated.yaw_rad, r.command.linear_mps, r.command.angular_radps,
        nav::ToString(r.mode), correction(r.track_yaw_correction),
        correction(r.floor_yaw_correction), correction(r.wall_yaw_correction), r.floor_refusal,
        CsvField(r.status));
  }
  return out;
}

nav::NavigatorOptions NavOptionsFrom(const FloornavConfig& config) {
  return nav::MakeNavigatorOptions(config.nav, config.vision, config.mapping, config.planning,
                                   config.localization);
}

}  // namespace

json ToJson(const PhaseReport& p) {
  json j;
  j["name"] = p.name;
  j["reached"] = p.reached;
  j["mode"] = p.mode;
  j["status"] = p.status;
  j["collisions"] = p.collisions;
  j["time_s"] = p.time_s;
  j["distance_m"] = p.distance_m;
  j["start"] = PointJson(p.start);
  j["goal"] = p.goal ? PointJson(*p.goal) : json(nullptr);
  j["goal_error_m"] = p.goal_error_m;
  j["shortest_path_m"] = OptionalJson(p.shortest_path_m);
  j["path_ratio"] = OptionalJson(p.path_ratio);
  j["final_position_error_m"] = p.final_position_error_m;
  j["final_yaw_error_rad"] = p.final_yaw_error_rad;
  j["localization_time_s"] = OptionalJson(p.localization_time_s);
  j["localization_error_m"] = OptionalJson(p.localization_error_m);
  j["localization_yaw_error_rad"] = OptionalJson(p.localization_yaw_error_rad);
  j["replans"] = p.replans;
  j["sonar_stops"] = p.sonar_stops;
  j["give_ways"] = p.give_ways;
  j["sonar_obstacles"] = p.sonar_obstacles;
  j["stalls"] = p.stalls;
  j["recoveries"] = p.recoveries;
  j["relocalizations"] = p.relocalizations;
  j["map_accuracy"] = {{"agreement", p.map.agreement},
                       {"free_precision", p.map.free_precision},
                       {"free_coverage", p.map.free_coverage},
                       {"known_cells", p.map.known_cells}};
  return j;
}

json ToJson(const MissionReport& r) {
  json j;
  j["world"] = r.world;
  j["robot"] = r.robot;
  j["camera_source"] = r.camera_source;
  j["calibration"] = r.calibration;
  j["phases"] = json::array();
  for (const auto& p : r.phases) j["phases"].push_back(ToJson(p));
  j["sim_time_s"] = r.sim_time_s;
  j["wall_time_s"] = r.wall_time_s;
  j["median_cycle_ms"] = r.median_cycle_ms;
  j["total_collisions"] = r.total_collisions;
  j["kidnap_pose"] = r.kidnap_pose
                         ? json::array({r.kidnap_pose->x, r.kidnap_pose->y, r.kidnap_pose->yaw_rad})
                         : json(nullptr);
  j["notes"] = r.notes;
  return j;
}

std::string Summary(const MissionReport& r) {
  std::string s =
      fmt::format("mission on {} ({} robot), camera: {}\n", r.world, r.robot, r.camera_source);
  for (const auto& p : r.phases) {
    const bool survey = p.name == "survey";  // no goal: it ends on time
    s += fmt::format("  {:<10} {:<8} {:5.1f} s  {:5.1f} m", p.name,
                     survey ? "done" : (p.reached ? "reached" : "NOT reached"), p.time_s,
                     p.distance_m);
    if (p.path_ratio) s += fmt::format("  path x{:.2f} of shortest", *p.path_ratio);
    s += fmt::format("  collisions {}", p.collisions);
    if (p.localization_error_m)
      s += fmt::format("  localized in {:.0f} s, error {:.2f} m", *p.localization_time_s,
                       *p.localization_error_m);
    s += fmt::format("  pose error {:.2f} m  map agreement {:.0f}%\n", p.final_position_error_m,
                     100.0 * p.map.agreement);
    if (!p.reached && !survey) s += "             " + p.status + "\n";
  }
  s += fmt::format("  {:.0f} s simulated in {:.1f} s; median navigator cycle {:.2f} ms\n",
                   r.sim_time_s, r.wall_time_s, r.median_cycle_ms);
  for (const auto& n : r.notes) s += "  note: " + n + "\n";
  return s;
}

Expected<MissionReport> RunMission(const MissionOptions& options, const FloornavConfig& config) {
  const auto wall0 = std::chrono::steady_clock::now();
  MissionReport report;
  report.robot = options.robot;
  auto world = sim::LoadWorld(options.world);
  if (!world) return tl::unexpected(world.error());
  report.world = world->name;
  const nav::NavigatorOptions nav_options = NavOptionsFrom(config);
  if (auto ok = nav::Validate(nav_options); !ok) return tl::unexpected(ok.error());
  MissionOptions named = options;
  for (auto [name, point, flag] :
       {std::tuple{&options.goal_name, &named.goal, "--goal"},
        std::tuple{&options.second_goal_name, &named.second_goal, "--second-goal"}}) {
    if (!*name) continue;
    auto it = std::find_if(world->goals.begin(), world->goals.end(),
                           [&](const auto& g) { return g.name == **name; });
    if (it == world->goals.end()) {
      std::string known;
      for (const auto& g : world->goals) known += (known.empty() ? "" : ", ") + g.name;
      return MakeError(ErrorCode::kUsage,
                       "{} {}: expected x,y in metres or one of the goals of {} ({})", flag, **name,
                       world->name, known.empty() ? "none" : known);
    }
    *point = it->position;
  }

  // 1. Calibration.
  auto camera = ObtainCamera(options, config, *world, report);
  if (!camera) return tl::unexpected(camera.error());

  auto truth = Truth::Make(*world, nav_options, config.mapping.grid.resolution_m);
  if (!truth) return tl::unexpected(Annotate(truth.error(), "true map"));
  auto rig = Rig::Create(*world, config, nav_options, *camera, options.robot,
                         options.control_period_s, options.frame_every);
  if (!rig) return tl::unexpected(rig.error());
  Rig& r = **rig;
  if (!options.record_dir.empty()) {
    if (auto ok = r.StartRecording(options.record_dir, config); !ok)
      return tl::unexpected(Annotate(ok.error(), "--record"));
  }
  std::mt19937_64 rng(options.seed ^ config.random_seed);

  // Goals: given, the world's, or random reachable ones.
  const Pose2 start = r.sim().TruePose();
  std::optional<Point2> goal1 = named.goal;
  std::optional<Point2> goal2 = named.second_goal;
  if (!goal1 && !options.explore && !world->goals.empty()) goal1 = world->goals[0].position;
  if (!goal2 && world->goals.size() >= 2) goal2 = world->goals[1].position;
  if (!goal1 && !options.explore) {
    goal1 = truth->RandomReachable(rng, start.translation(), 4.0, 15.0);
    if (!goal1) return MakeError(ErrorCode::kNoPath, "no reachable goal found in {}", world->name);
  }
  if (goal1 && !options.explore) {
    if (auto ok = truth->CheckGoal(*goal1, "the goal", start.translation()); !ok)
      return tl::unexpected(ok.error());
  }
  if (goal2 && options.kidnap) {
    if (auto ok = truth->CheckGoal(*goal2, "the second goal", std::nullopt); !ok)
      return tl::unexpected(ok.error());
  }

  const double budget_cycles =
      (options.kidnap ? 2.0 : 1.0) * options.phase_timeout_s / options.control_period_s;
  Progress progress("mission", static_cast<long>(budget_cycles), stderr, options.show_progress);
  long done = 0;
  std::vector<std::vector<Point2>> paths;
  std::vector<Point2> goals;

  // 2. Go to the goal (or explore) from a known start.
  r.StartNavigatorOnTheTruth();
  PhaseReport phase2;
  if (options.explore) {
    r.nav().Explore();
  } else {
    goals.push_back(*goal1);
    phase2.goal = goal1;
    auto plan = r.nav().SetGoal(*goal1);
    if (plan) paths.push_back(plan->path.waypoints);
  }
  RunPhase(r, options.explore ? "explore" : "goto", options.phase_timeout_s, &progress, &done,
           phase2, *truth);
  report.phases.push_back(phase2);

  // 3. Kidnapped: carried to an unknown pose, localize against the map built so far.
  if (options.kidnap) {
    if (phase2.reached && options.look_around_rad > 0) {
      // Look around at the goal: one turn in place maps the room the robot stands in, the
      // place it will be carried to.
      const double rate = config.nav.recovery.look_around_radps;
      const double t_turn = options.look_around_rad / rate;
      for (double t = 0; t < t_turn; t += options.control_period_s) r.Cycle("look-around", rate);
      for (int i = 0; i < 10; ++i) r.Cycle("look-around");  // settle
      report.notes.push_back(fmt::format(
          "after the first goal the robot turned {:.0f} deg in place to map its surroundings",
          RadToDeg(options.look_around_rad)));
    }
    if (phase2.reached && options.survey_s > 0) {
      PhaseReport survey;
      const int visited = SurveyRoom(r, options, *truth, &progress, &done, survey);
      report.phases.push_back(survey);
      report.notes.push_back(fmt::format(
          "before the kidnapping the robot surveyed the room for {:.0f} s (drove towards {} "
          "unmapped edges of its floor, {:.1f} m, {} collisions) to map the walls beyond the "
          "mapping range of the goal",
          survey.time_s, visited, survey.distance_m, survey.collisions));
    }
    const mapping::OccupancyGrid built = r.nav().MapSnapshot();
    auto choice = PickKidnapPose(rng, *truth, built, r.sim().TruePose().translation(), r.sim(),
                                 config.mapping.frame.max_range_m);
    if (!choice) {
      report.notes.push_back(
          "kidnapping skipped: no clear place that the built map knows well enough (70% of the "
          "walls and floor in view) away from the walking people");
    } else {
      const Pose2 pose = choice->pose;
      report.kidnap_pose = pose;
      report.notes.push_back(fmt::format(
          "carried to ({:.2f}, {:.2f}, {:.0f} deg): the built map knows {:.0f}% of the walls and "
          "{:.0f}% of the floor in view there",
          pose.x, pose.y, RadToDeg(pose.yaw_rad), 100.0 * choice->coverage.walls,
          100.0 * choice->coverage.free));
      if (!goal2) goal2 = truth->RandomReachable(rng, pose.translation(), 3.0, 12.0);
      if (!goal2) goal2 = start.translation();
      r.sim().Teleport(pose);
      r.nav().SetReferenceMap(built);
      r.nav().LocalizeGlobally();
      PhaseReport phase3;
      phase3.goal = goal2;
      goals.push_back(*goal2);
      (void)r.nav().SetGoal(*goal2);
      RunPhase(r, "kidnapped", options.phase_timeout_s, &progress, &done, phase3, *truth);
      if (!phase3.localization_time_s) {
        report.notes.push_back("phase 3: the robot did not localize against the built map");
      } else if (phase3.localization_error_m && *phase3.localization_error_m > 1.0) {
        report.notes.push_back(
            fmt::format("phase 3: the robot localized at a WRONG pose ({:.2f} m from the truth)",
                        *phase3.localization_error_m));
      }
      report.phases.push_back(phase3);
    }
  }
  const nav::NavigatorState final_state = r.nav().State();
  if (!final_state.path.waypoints.empty()) paths.push_back(final_state.path.waypoints);
  progress.Finish(final_state.status_text);

  report.sim_time_s = r.sim().TimeS();
  report.total_collisions = r.sim().CollisionCount();
  report.median_cycle_ms = Median(r.cycle_ms());
  for (const auto& p : report.phases)
    if (!p.reached && p.name != "survey")  // a survey has no goal: it ends on time
      report.notes.push_back(fmt::format("phase {} not reached: {}", p.name, p.status));

  if (!options.record_dir.empty()) {
    // A recording that failed part way (a full disk) is said, not fatal: the run and its report
    // are worth more than the recording.
    auto frames = r.FinishRecording();
    report.notes.push_back(
        frames ? fmt::format("recorded {} frames in {}", *frames, options.record_dir)
               : "the recording stopped early: " + frames.error().ToString());
  }

  // 4. Outputs.
  if (options.write_files) {
    if (auto ok = EnsureDirectory(options.out_dir); !ok) return tl::unexpected(ok.error());
    const std::string dir = options.out_dir + "/";
    const mapping::OccupancyGrid map = r.nav().MapSnapshot();
    if (auto ok = mapping::SaveRosMap(map, dir + "map.yaml"); !ok)
      return tl::unexpected(ok.error());
    const cv::Mat picture =
        DrawMissionMap(map, r.rows(), paths, goals, r.sim().TruePose(), PictureRadiusM(r.sim()));
    if (auto ok = mapping::SaveMapImage(picture, dir + "map.png"); !ok)
      return tl::unexpected(ok.error());
    if (auto ok = WriteFileAtomic(dir + "trajectory.csv", TrajectoryCsv(r.rows())); !ok)
      return tl::unexpected(ok.error());
    report.wall_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    if (auto ok = WriteFileAtomic(dir + "report.json", ToJson(report).dump(2) + "\n"); !ok)
      return tl::unexpected(ok.error());
  }
  report.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return report;
}

namespace {
std::atomic<bool> g_interrupted{false};
void OnInterrupt(int) { g_interrupted = true; }
}  // namespace

json ToJson(const RobotMissionReport& r) {
  return {{"reached", r.reached}, {"status", r.status},
          {"time_s", r.time_s},   {"distance_m", r.distance_m},
          {"frames", r.frames},   {"median_cycle_ms", r.median_cycle_ms},
          {"robot", r.robot_name}};
}

Expected<RobotMissionReport> RunRobotMission(const RobotMissionOptions& options,
                                             const FloornavConfig& config) {
  RobotMissionReport report;
  const nav::NavigatorOptions nav_options = NavOptionsFrom(config);
  if (auto ok = nav::Validate(nav_options); !ok) return tl::unexpected(ok.error());
  auto file = camera::LoadCameraFile(options.camera_file, config.camera.file);
  if (!file) return tl::unexpected(file.error());
  if (!file->has_floor_to_base)
    return MakeError(ErrorCode::kConfig,
                     "{}: the camera file has no floor-to-robot calibration (run `floornav "
                     "calibrate robot` first, docs/real-robot.md)",
                     options.camera_file);
  SteadyClock clock;
  auto link = robot::OpenSerialPort(options.device, options.baud);
  if (!link) return tl::unexpected(link.error());
  robot::P2osRobot base(std::move(*link), clock, robot::P2osOptions{});
  auto sleep_a_bit = [] { std::this_thread::sleep_for(std::chrono::milliseconds(20)); };
  if (auto ok = base.Connect(FromSeconds(10.0), sleep_a_bit); !ok)
    return tl::unexpected(Annotate(ok.error(), "connecting to the robot on " + options.device));
  report.robot_name = base.identity().name;
  auto camera_source = robot::OpenCvCameraSource::Open(options.camera_device, clock);
  if (!camera_source) {
    (void)base.Stop();
    return tl::unexpected(camera_source.error());
  }
  nav::Navigator navigator(file->camera, nav_options, base.SonarLayout());
  std::optional<RunRecorder> recorder;
  if (!options.record_dir.empty()) {
    sim::RecordingHeader header;
    header.source = "robot";
    header.world = report.robot_name;
    header.camera = file->camera;
    for (const auto& t : base.SonarLayout()) header.sonar_poses.push_back(t.T_base_sonar);
    header.sonar_max_range_m = robot::P2osOptions{}.sonar_max_range_m;
    auto created = RunRecorder::Create(options.record_dir, header);
    if (!created) {
      (void)base.Stop();
      return tl::unexpected(Annotate(created.error(), "--record"));
    }
    recorder.emplace(std::move(*created));
  }
  std::vector<TrajectoryRow> rows;
  std::vector<double> cycle_ms;
  const Timestamp t0 = clock.Now();
  Progress progress("robot", static_cast<long>(options.timeout_s / options.control_period_s),
                    stderr, options.show_progress);
  bool started = false;
  long cycle = 0;
  Expected<void> failure{};
  g_interrupted = false;
  auto previous_handler = std::signal(SIGINT, OnInterrupt);
  while (ToSeconds(clock.Now() - t0) < options.timeout_s && !g_interrupted) {
    const Timestamp cycle_start = clock.Now();
    if (auto ok = base.Service(); !ok) {
      failure = ok;
      break;
    }
    nav::SensorInputs in;
    in.now = cycle_start;
    auto odom = base.ReadOdometry();
    if (!odom) {
      failure = tl::unexpected(odom.error());
      break;
    }
    in.odometry = *odom;
    if (auto sonar = base.ReadSonar()) in.sonar = *sonar;
    if (auto frame = camera_source.value()->Capture()) in.frame = std::move(*frame);
    const auto w0 = std::chrono::steady_clock::now();
    const nav::VelocityCommand cmd = navigator.Update(in);
    cycle_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count());
    if (!started) {
      navigator.SetPose({});  // the start is the map origin
      if (options.explore) {
        navigator.Explore();
      } else if (options.goal) {
        (void)navigator.SetGoal(*options.goal);
      }
      started = true;
    }
    if (auto ok = base.SetVelocity(cmd.linear_mps, cmd.angular_radps); !ok) {
      failure = ok;
      break;
    }
    if (recorder && in.frame) {
      if (auto ok = recorder->Add(ToSeconds(cycle_start - t0), *in.frame, in.odometry, in.sonar,
                                  cmd, std::nullopt);
          !ok) {
        spdlog::warn("recording stopped: {}", ok.error().ToString());
        recorder.reset();
      }
    }
    const nav::NavigatorState s = navigator.State();
    rows.push_back({ToSeconds(cycle_start - t0), "robot", s.T_map_base, s.T_map_base, cmd, s.mode});
    if (++cycle % 10 == 0) progress.Update(cycle, s.status_text);
    if (started && Finished(s.mode)) break;
    const Timestamp next = cycle_start + FromSeconds(options.control_period_s);
    while (clock.Now() < next) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  (void)base.Stop();
  (void)base.Service();
  std::signal(SIGINT, previous_handler);
  if (recorder) (void)recorder->Close();
  const nav::NavigatorState s = navigator.State();
  progress.Finish(s.status_text);
  report.reached = s.mode == nav::Mode::kReached;
  report.status = failure ? s.status_text : failure.error().ToString();
  report.time_s = ToSeconds(clock.Now() - t0);
  report.distance_m = s.distance_driven_m;
  report.frames = static_cast<int>(s.timings.frames);
  report.median_cycle_ms = Median(cycle_ms);
  if (auto ok = EnsureDirectory(options.out_dir); !ok) return tl::unexpected(ok.error());
  const std::string dir = options.out_dir + "/";
  const mapping::OccupancyGrid map = navigator.MapSnapshot();
  if (auto ok = mapping::SaveRosMap(map, dir + "map.yaml"); !ok) return tl::unexpected(ok.error());
  std::vector<Point2> goals;
  if (options.goal) goals.push_back(*options.goal);
  mapping::MapDrawing d;
  d.estimated_trajectory = s.trajectory;
  d.path = s.path.waypoints;
  d.goals = goals;
  d.robot = s.T_map_base;
  d.robot_radius_m = robot::BoundingRadiusM(config.robot.footprint);
  if (auto ok = mapping::SaveMapImage(mapping::RenderMapImage(map, d), dir + "map.png"); !ok)
    return tl::unexpected(ok.error());
  if (auto ok = WriteFileAtomic(dir + "trajectory.csv", TrajectoryCsv(rows)); !ok)
    return tl::unexpected(ok.error());
  if (auto ok = WriteFileAtomic(dir + "report.json", ToJson(report).dump(2) + "\n"); !ok)
    return tl::unexpected(ok.error());
  if (!failure) return tl::unexpected(failure.error());
  return report;
}

json ToJson(const AcceptanceReport& r) {
  json j;
  j["keep_map"] = r.keep_map;
  j["total_goals"] = r.total_goals;
  j["total_reached"] = r.total_reached;
  j["total_collisions"] = r.total_collisions;
  j["reached_fraction"] = r.reached_fraction;
  j["mean_time_s"] = r.mean_time_s;
  j["mean_path_ratio"] = r.mean_path_ratio;
  j["wall_time_s"] = r.wall_time_s;
  j["worlds"] = json::array();
  for (const auto& w : r.worlds)
    j["worlds"].push_back({{"world", w.world},
                           {"goals", w.goals},
                           {"reached", w.reached},
                           {"collisions", w.collisions},
                           {"mean_time_s", w.mean_time_s},
                           {"mean_path_ratio", w.mean_path_ratio}});
  j["goals"] = json::array();
  for (const auto& g : r.goals)
    j["goals"].push_back({{"world", g.world},
                          {"start", PointJson(g.start)},
                          {"goal", PointJson(g.goal)},
                          {"reached", g.reached},
                          {"collisions", g.collisions},
                          {"time_s", g.time_s},
                          {"distance_m", g.distance_m},
                          {"shortest_path_m", g.shortest_path_m},
                          {"path_ratio", FiniteOrNull(g.path_ratio)},
                          {"goal_error_m", g.goal_error_m},
                          {"final_position_error_m", g.final_position_error_m},
                          {"final_yaw_error_rad", g.final_yaw_error_rad},
                          {"carried_m", g.carried_m},
                          {"status", g.status}});
  return j;
}

std::string Summary(const AcceptanceReport& r) {
  std::string s = fmt::format(
      "acceptance: random reachable goals, {}\n",
      r.keep_map ? "one run per world (map and pose estimate kept from goal to goal)"
                 : "each from where the last ended with the true pose and an empty map");
  for (const auto& w : r.worlds)
    s += fmt::format(
        "  {:<28} {:2d}/{:2d} reached  collisions {}  mean time {:5.1f} s  mean "
        "path ratio {:.2f}\n",
        w.world, w.reached, w.goals, w.collisions, w.mean_time_s, w.mean_path_ratio);
  // The goals that failed, with the navigator's last word: where to look first.
  int listed = 0;
  for (std::size_t i = 0; i < r.goals.size(); ++i) {
    const GoalOutcome& g = r.goals[i];
    if (g.reached && g.collisions == 0) continue;
    if (++listed > 12) {
      s += "  ... (acceptance.json lists every goal)\n";
      break;
    }
    s += fmt::format(
        "  {} ({:.1f}, {:.1f}) -> ({:.1f}, {:.1f}): {}{}{}\n", g.world, g.start.x, g.start.y,
        g.goal.x, g.goal.y, g.reached ? "reached" : g.status,
        g.collisions > 0 ? fmt::format(", {} collisions", g.collisions) : "",
        g.carried_m > 0 ? fmt::format(" (carried {:.2f} m to start)", g.carried_m) : "");
  }
  s += fmt::format(
      "  total {}/{} reached ({:.0f}%), {} collisions, mean time {:.1f} s, mean path "
      "ratio {:.2f}, {:.0f} s wall\n",
      r.total_reached, r.total_goals, 100.0 * r.reached_fraction, r.total_collisions, r.mean_time_s,
      r.mean_path_ratio, r.wall_time_s);
  return s;
}

namespace {

// A world's name as a file name part: letters, digits and '-'; anything else '_'.
std::string FileNamePart(std::string name) {
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-') c = '_';
  return name;
}

// The navigator's current path, as the list of paths DrawMissionMap takes (empty: none).
std::vector<std::vector<Point2>> CurrentPaths(Rig& r) {
  const nav::NavigatorState s = r.nav().State();
  if (s.path.waypoints.empty()) return {};
  return {s.path.waypoints};
}

// DIR/missed-WORLD-goalN.png: the goal's map, its true and estimated trajectories (phase
// goalN only), the navigator's last path, and the start and goal.
Expected<void> WriteMissedGoalMap(Rig& r, const sim::World& world, int goal_number,
                                  const GoalOutcome& o, const std::string& dir) {
  const std::string phase = fmt::format("goal{}", goal_number);
  std::vector<TrajectoryRow> rows;
  for (const TrajectoryRow& row : r.rows())
    if (row.phase == phase) rows.push_back(row);
  const cv::Mat picture =
      DrawMissionMap(r.nav().MapSnapshot(), rows, CurrentPaths(r), {o.start, o.goal},
                     r.sim().TruePose(), PictureRadiusM(r.sim()));
  return mapping::SaveMapImage(
      picture, fmt::format("{}/missed-{}-{}.png", dir, FileNamePart(world.name), phase));
}

}  // namespace

Expected<AcceptanceReport> RunAcceptance(const AcceptanceOptions& options,
                                         const FloornavConfig& config) {
  const auto wall0 = std::chrono::steady_clock::now();
  AcceptanceReport report;
  report.keep_map = options.keep_map;
  const nav::NavigatorOptions nav_options = NavOptionsFrom(config);
  if (auto ok = nav::Validate(nav_options); !ok) return tl::unexpected(ok.error());
  const long total = static_cast<long>(options.worlds.size()) * options.goals_per_world;
  Progress progress("acceptance", total, stderr, options.show_progress);
  long done = 0;
  double sum_time = 0.0, sum_ratio = 0.0;
  int n_ratio = 0, n_time = 0;
  for (std::size_t wi = 0; wi < options.worlds.size(); ++wi) {
    auto world = sim::LoadWorld(options.worlds[wi]);
    if (!world) return tl::unexpected(world.error());
    // People walking the corridor stay: they are part of the test.
    auto truth = Truth::Make(*world, nav_options, config.mapping.grid.resolution_m);
    if (!truth) return tl::unexpected(Annotate(truth.error(), "true map"));
    const camera::FloorCamera camera = sim::TrueFloorCamera(config.sim.camera);
    auto rig = Rig::Create(*world, config, nav_options, camera, options.robot,
                           options.control_period_s, options.frame_every);
    if (!rig) return tl::unexpected(rig.error());
    Rig& r = **rig;
    r.StartNavigatorOnTheTruth();
    std::mt19937_64 rng(options.seed * 7919 + wi);
    AcceptanceReport::WorldSummary ws;
    ws.world = world->name;
    double w_time = 0.0, w_ratio = 0.0;
    int w_ratio_n = 0;
    for (int gi = 0; gi < options.goals_per_world; ++gi) {
      GoalOutcome o;
      o.world = world->name;
      o.start = r.sim().TruePose().translation();
      if (!options.keep_map && gi > 0) r.ResetNavigator(camera, nav_options);
      auto goal = truth->RandomReachable(rng, o.start, options.min_goal_distance_m,
                                         options.max_goal_distance_m);
      if (!goal) goal = truth->RandomReachable(rng, o.start, 0.5, 1e9);
      if (!goal) {
        // The last goal left the robot where the planner's robot cannot stand (pressed into a
        // corner, or in a pocket of free space too small for a goal): carried to the nearest
        // open spot connected to the world's start, as an operator would, and said so.
        const Point2 world_start = world->start.translation();
        const auto open = truth->NearestOpen(
            o.start, 5.0, [&](Point2 p) { return truth->Shortest(p, world_start).has_value(); });
        if (open) {
          o.carried_m = Distance(*open, o.start);
          r.sim().Teleport({open->x, open->y, r.sim().TruePose().yaw_rad});
          r.ResetNavigator(camera, nav_options);
          o.start = *open;
          goal = truth->RandomReachable(rng, o.start, options.min_goal_distance_m,
                                        options.max_goal_distance_m);
          if (!goal) goal = truth->RandomReachable(rng, o.start, 0.5, 1e9);
        }
      }
      if (!goal)
        return MakeError(ErrorCode::kNoPath, "{}: no reachable goal from ({:.2f}, {:.2f})",
                         world->name, o.start.x, o.start.y);
      o.goal = *goal;
      o.shortest_path_m = truth->Shortest(o.start, o.goal).value_or(0.0);
      (void)r.nav().SetGoal(o.goal);
      PhaseReport p;
      p.goal = o.goal;
      RunPhase(r, fmt::format("goal{}", gi + 1), options.goal_timeout_s, nullptr, nullptr, p,
               *truth);
      o.reached = p.reached;  // the navigator's word and the truth (RunPhase)
      o.collisions = p.collisions;
      o.time_s = p.time_s;
      o.distance_m = p.distance_m;
      o.path_ratio = o.shortest_path_m > 0.05 ? o.distance_m / o.shortest_path_m : NAN;
      o.status = p.status;
      o.goal_error_m = p.goal_error_m;
      o.final_position_error_m = p.final_position_error_m;
      o.final_yaw_error_rad = p.final_yaw_error_rad;
      ++ws.goals;
      ws.collisions += o.collisions;
      if (o.reached) {
        ++ws.reached;
        w_time += o.time_s;
        if (std::isfinite(o.path_ratio)) {
          w_ratio += o.path_ratio;
          ++w_ratio_n;
        }
      }
      if (!options.out_dir.empty() && (!o.reached || o.collisions > 0)) {
        // A missed goal's own picture: its map, trajectories and last path, before the next
        // goal resets the map.
        if (auto ok = WriteMissedGoalMap(r, *world, gi + 1, o, options.out_dir); !ok)
          return tl::unexpected(ok.error());
      }
      report.goals.push_back(o);
      progress.Update(++done, fmt::format("{} goal {}: {}", world->name, gi + 1,
                                          o.reached ? "reached" : "failed"));
    }
    if (!options.out_dir.empty()) {
      std::vector<Point2> goal_points;
      for (const auto& g : report.goals)
        if (g.world == world->name) goal_points.push_back(g.goal);
      const std::string file = FileNamePart(world->name);
      const cv::Mat picture =
          DrawMissionMap(r.nav().MapSnapshot(), r.rows(), CurrentPaths(r), goal_points,
                         r.sim().TruePose(), PictureRadiusM(r.sim()));
      if (auto ok = mapping::SaveMapImage(picture, options.out_dir + "/map-" + file + ".png"); !ok)
        return tl::unexpected(ok.error());
      // Every goal's true and estimated poses (phase goalN): where a missed goal went wrong.
      if (auto ok = WriteFileAtomic(options.out_dir + "/trajectory-" + file + ".csv",
                                    TrajectoryCsv(r.rows()));
          !ok)
        return tl::unexpected(ok.error());
    }
    ws.mean_time_s = ws.reached > 0 ? w_time / ws.reached : 0.0;
    ws.mean_path_ratio = w_ratio_n > 0 ? w_ratio / w_ratio_n : 0.0;
    sum_time += w_time;
    n_time += ws.reached;
    sum_ratio += w_ratio;
    n_ratio += w_ratio_n;
    report.total_goals += ws.goals;
    report.total_reached += ws.reached;
    report.total_collisions += ws.collisions;
    report.worlds.push_back(ws);
  }
  progress.Finish();
  report.reached_fraction =
      report.total_goals > 0 ? static_cast<double>(report.total_reached) / report.total_goals : 0;
  report.mean_time_s = n_time > 0 ? sum_time / n_time : 0.0;
  report.mean_path_ratio = n_ratio > 0 ? sum_ratio / n_ratio : 0.0;
  report.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return report;
}

}  // namespace floornav::app
