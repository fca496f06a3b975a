// The navigator's parts and mode machine (navigator.cc: the public calls; navigator_cycle.cc:
// one control cycle; navigator_drive.cc: planning, path following and recovery). Private to the
// nav module.
#pragma once

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "floornav/nav/explorer.h"
#include "floornav/nav/live_map.h"
#include "floornav/nav/navigator.h"
#include "floornav/nav/pose_corrector.h"
#include "floornav/nav/recovery.h"
#include "floornav/nav/relocalizer.h"
#include "floornav/nav/route_planner.h"
#include "floornav/nav/safety_governor.h"

namespace floornav::nav {

struct Navigator::Impl {
  Impl(camera::FloorCamera cam, NavigatorOptions opts,
       const std::vector<robot::SonarTransducer>& sonar_layout);

  // --- configuration and parts ---
  camera::FloorCamera camera;
  NavigatorOptions options;
  // Frames to maps (segmentation, the masks' and the sonar's votes) for the live map and the
  // relocalizer's local map.
  mapping::FramePipeline pipeline;
  LiveMap live;
  RoutePlanner route;
  PathFollower follower;
  PoseCorrector corrector;
  SafetyGovernor governor;
  Explorer explorer;
  Recovery recovery;
  Relocalizer relocalizer;
  // The front clearance below which the segmentation's floor reference holds what the sonar
  // sees ahead (NavigatorTuning::skip_frames_facing_obstacle).
  double reference_clearance_m;

  // --- state ---
  NavigatorState st;  // published by State(); the pose fields come from `pose`
  PoseFrames pose;
  Mode paused_from = Mode::kIdle;
  bool have_time = false;
  Timestamp now{0};
  Timestamp last_time{0};
  bool have_odom = false;
  Pose2 last_odom_pose;
  double odom_angular_radps = 0.0;    // the last odometry's yaw rate
  double odom_linear_mps = 0.0;       // ... and speed
  std::optional<Pose2> pending_pose;  // SetPose before the first odometry
  bool home_set = false;
  bool have_frame_time = false;
  Timestamp last_frame_time{0};
  cv::Mat last_mask;
  cv::Mat last_frame;
  double trajectory_last_yaw = 0.0;
  // Localization: the distance driven at the last trusted fix (SetPose, an accepted global
  // localization), and the estimate a RelocalizeFromEstimate() started from (kept when the
  // procedure times out).
  double fix_distance_m = 0.0;
  std::optional<EstimatePrior> estimate_prior;
  // Goal, plan and progress.
  std::uint64_t checked_map_version = 0;
  Timestamp last_path_check{0};
  Timestamp last_improvement_check{0};
  Timestamp last_failure{0};
  Timestamp goal_start{0};
  bool replan_requested = false;
  bool first_plan_of_goal = true;
  int plan_failures = 0;
  Timestamp view_start{0};  // when the frontier view driven to was chosen
  double best_remaining = std::numeric_limits<double>::infinity();
  Timestamp progress_time{0};
  Point2 progress_position;  // where the robot was at progress_time

  // --- small helpers ---
  bool Moving(Mode m) const {
    return m == Mode::kGoTo || m == Mode::kExplore || m == Mode::kReturnHome;
  }
  void SetStatus(std::string text) { st.status_text = std::move(text); }
  const mapping::OccupancyGrid* reference() const { return relocalizer.reference(); }
  Point2 position() const { return pose.T_map_base.translation(); }
  NavigatorState Published() const;

  // --- goals and modes (navigator_drive.cc) ---
  void ResetProgress();
  void StartGoal(Mode mode);
  void Fail(const std::string& why);
  void SetDrivingStatus();
  void SetSqueeze(bool on) { route.SetSqueeze(on, position()); }
  Expected<void> RefreshPlannerMap();
  Expected<planning::PlanResult> PlanToGoal();
  Expected<planning::PlanResult> PlanOnce();
  void AdoptPath(const planning::PlanResult& result);
  VelocityCommand NavigateStep(double dt);
  // Frontier exploration's part of a cycle: false when the cycle ends with a stop.
  bool ExploreStep();
  bool SelectView();
  bool PlanToView(const std::vector<ExploreView>& views);
  ViewReach ViewClearance() const;
  ExploreEnd FinalExploration();
  void EndExploration(const std::string& why);
  void CheckPath();
  void LookForBetterPath();
  VelocityCommand FollowPath(double dt);
  void OnPathDone();
  void OnPlanFailure(const Error& error);
  void ForgetObstacles(const Error& error);
  void StartRecovery(RecoveryStep step);
  void EndRecovery();
  void BackOffAndReplan();
  VelocityCommand RecoveryCommand();

  // --- one cycle (navigator_cycle.cc) ---
  VelocityCommand Update(const SensorInputs& in);
  bool TakeOdometry(const robot::Odometry& odometry);
  void ProcessSonar(const robot::SonarScan& scan);
  void ProcessFrame(const robot::Frame& frame);
  void CorrectPose(bool facing_obstacle);
  void IntegrateFrame();
  bool FacingObstacle() const;
  void TrackStep();
  VelocityCommand ModeCommand(double dt);
  // Enters kLocalizing (LocalizeGlobally, RelocalizeFromEstimate): the live and local maps
  // restart, map->odom is unknown until a candidate is accepted.
  void StartLocalizing(std::optional<EstimatePrior> prior);
  VelocityCommand LocalizeStep();
  void ApplyCorrection(const MapCorrection& correction);
  // The safety governor's part of a cycle: giving way, the sweep guard, the sonar filter, the
  // block handling and the stall check.
  VelocityCommand Govern(VelocityCommand cmd);
  void HandleBlock(const SafetyFilterResult& filtered, const VelocityCommand& wanted,
                   bool giving_way);
  bool GivingWay();
  void GiveWay();
  bool FollowedByAMover();
  bool MarkSonarObstacles();
  void MarkForPlanning(const std::vector<Point2>& points_base);
  bool Stalled();
  std::vector<Point2> SweepPoints() const;
  VelocityCommand GuardSweep(const VelocityCommand& cmd);
  void RecordTrajectory();
};

}  // namespace floornav::nav
