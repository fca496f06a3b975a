// The simulated robot a run drives: the simulator, the robot base (the simulator directly or
// through the P2OS emulator and floornav's P2OS driver) and the navigator, stepped one control
// cycle at a time, with a trajectory row per cycle and (optionally) a recording of the frames.
#pragma once

#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "floornav/camera/floor_camera.h"
#include "floornav/core/clock.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/eval/run_recorder.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/nav/navigator.h"
#include "floornav/sim/p2os_sim_robot.h"
#include "floornav/sim/simulator.h"
#include "floornav/sim/world.h"

namespace floornav::eval {

// One control cycle as the trajectory files show it.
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

// What a map picture of a run shows (the app draws and writes it).
struct RunPicture {
  mapping::OccupancyGrid map;
  std::vector<TrajectoryRow> rows;         // the true and estimated trajectories
  std::vector<std::vector<Point2>> paths;  // planned paths: the last as the path, earlier lighter
  std::vector<Point2> goals;
  Pose2 robot;                  // the robot's true pose
  double robot_radius_m = 0.0;  // the disc the robot is drawn as: PictureRadiusM(simulator)
};

// The disc map pictures draw the robot as: the bounding radius of the simulated robot's (the
// robot model's) footprint.
double PictureRadiusM(const sim::Simulator& sim);

class Rig;

// What watches or steers a run from outside (a live view, a recording), called on the control
// loop's thread: `next_goal` before each cycle (a goal set from outside, in the map frame: the
// navigator drives there), `after_cycle` after each cycle's command, before the world steps (the
// simulator's true pose is still the sensing instant's). Both may be empty.
struct CycleHooks {
  std::function<std::optional<Point2>()> next_goal;
  std::function<void(Rig& rig, const nav::SensorInputs& inputs, nav::VelocityCommand command)>
      after_cycle;
};

class Rig {
 public:
  // robot_kind: "sim" or "p2os-sim" (kUnsupported otherwise); invalid sim options: kConfig.
  static Expected<std::unique_ptr<Rig>> Create(const sim::World& world,
                                               const sim::SimulatorOptions& sim_options,
                                               const nav::NavigatorOptions& nav_options,
                                               const camera::FloorCamera& camera,
                                               const std::string& robot_kind,
                                               double control_period_s, int frame_every);

  // One control cycle: read sensors, run the navigator, command the base, step the world.
  // `turn_radps`: the robot turns in place at this rate instead of the navigator's command (a
  // look around at a goal; the navigator keeps mapping and tracking what it sees).
  void Cycle(const std::string& phase, std::optional<double> turn_radps = std::nullopt);

  // Tells the navigator the robot's true pose, bound to the odometry of this same instant. The
  // last cycle's reading is one step old: a robot still turning would start with that step's
  // rotation as a heading error (6 degrees at the 1 rad/s turn rate). The odometry is the
  // robot's, the one every cycle gives the navigator (the P2OS driver's behind p2os-sim).
  void StartNavigatorOnTheTruth();

  // A fresh navigator (empty map) that knows the robot's true pose.
  void ResetNavigator(const camera::FloorCamera& camera, const nav::NavigatorOptions& options);

  void SetHooks(CycleHooks hooks) { hooks_ = std::move(hooks); }

  // Asks the run to end (a signal): the phase loops stop after the cycle in progress, and the
  // run reports what it has. Stays set.
  void RequestStop() { stop_requested_ = true; }
  bool StopRequested() const { return stop_requested_; }

  // Records every camera frame of the cycles to come in DIR (RunRecorder).
  Expected<void> StartRecording(const std::string& dir, const sim::SimulatorOptions& sim_options);
  // Closes the recording; the first write error of the run, if any. Returns the frame count.
  Expected<int> FinishRecording();

  sim::Simulator& sim() { return *sim_; }
  nav::Navigator& nav() { return *nav_; }
  // The robot base's sonar transducers (the P2OS driver's behind p2os-sim), in reading order.
  const std::vector<robot::SonarTransducer>& SonarLayout() const { return base_->SonarLayout(); }
  const std::vector<TrajectoryRow>& rows() const { return rows_; }
  // The true pose at the instant the navigator's current estimate is of (the last cycle's
  // sensing; the world has moved one step since): what estimate errors are measured against.
  const Pose2& TruePoseAtEstimate() const { return true_pose_at_estimate_; }
  const std::vector<double>& cycle_ms() const { return cycle_ms_; }
  double period_s() const { return ToSeconds(period_); }

 private:
  Rig() = default;

  // This cycle's row: the poses, the command and the corrections the navigator made.
  TrajectoryRow MakeRow(const std::string& phase, double sensed_s, nav::VelocityCommand cmd);
  void Record(const nav::SensorInputs& in, nav::VelocityCommand cmd);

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
  CycleHooks hooks_;
  bool stop_requested_ = false;
};

}  // namespace floornav::eval
