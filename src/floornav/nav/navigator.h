// The navigator: the paper's whole loop (Fig. 1, DESIGN §5) as one steppable object.
//
//   frame -> mapping::FramePipeline (floor segmentation -> vote grid, map frame, via
//            T_map_odom * odometry)
//   vote grid (+ reference map + sonar obstacles) -> planning grid -> visibility planner -> path
//   path -> follower -> sonar safety -> velocity command
//   recent local map (odom frame) -> map matcher against the reference map -> T_map_odom
//
// One Update() is one control cycle; the caller owns the robot, the camera and the clock and
// passes their readings in SensorInputs (time comes from inputs.now: no clock is read here, no
// file is touched). The same object runs on the simulator, on a recording and on a robot.
//
// Parts (each with its own header, options and tests): the navigator is a mode machine over
//   LiveMap         the live vote grid, transient obstacles, sonar and bumper marks, forgetting
//   RoutePlanner    planning on the composed grid, goal shifts, the door squeeze
//   PoseCorrector   scan tracker, floor odometry and wall axis fused into pose corrections, with
//                   the reasons a correction is refused
//   SafetyGovernor  sonar stop, giving way, stall and sweep guards
//   Explorer        the frontier choice (also the mission's survey)
//   Recovery        back-off and look-around steps
//   Relocalizer     global localization and relocalization against the reference map
// and PathFollower; internal/navigator_impl.h wires them together.
//
// Modes (NavigatorState::mode):
//   kGoTo        SetGoal(): plan with unknown space as free, drive, replan when new votes cut
//                the path (checked every replanning.path_check_period_s) or the robot leaves
//                it (replanning.off_path_m); a clearly shorter path (improvement_ratio) replaces
//                the current one. Reached = within follower.goal_tolerance_m, then the goal
//                heading if one was given.
//   kExplore     Explore(): "frontier" (default) drives to the view (a place on known floor and
//                a heading) whose camera footprint holds the most unknown floor per metre of
//                path, turns to it and looks, until no frontier is left that a reachable view
//                can see (status_text gives the reasons the last ones were dropped; the
//                state's `exploration` pictures the frontiers, why each was given up, and the
//                view); "paper" heads for an unreachable goal with unknown space planned as free
//                until every route is ruled out (kNoPath), which maps everything reachable on
//                the way.
//   kReturnHome  ReturnHome(): go to the home position (first pose, or the last SetPose()).
//   kLocalizing  with a reference map and an unknown start (LocalizeGlobally()): turn in place
//                and move a little to build a local map, match it (MapMatcher::Match) until a
//                confident pose is found, then continue with the pending goal.
//   kRecovering  stuck (no progress for recovery.stuck_window_s) or blocked for too long: back
//                off, then turn in place to look around; each step is time-limited; after
//                recovery.max_consecutive recoveries without progress the goal fails.
//   kPaused      Pause(); Resume() returns to the previous mode.
//   kReached / kFailed / kIdle: the robot stands still; status_text says why.
//
// Sonar safety: forward motion stops when an echo lies in the forward corridor closer than
// safety.stop_distance_m; turning in place and backing out stay allowed. An obstacle that stays
// longer than safety.blocked_wait_s is put into the planning map (for
// replanning.sonar_obstacle_lifetime_s) and the robot switches to another path; a block that
// marking does not resolve (an echo at a cone edge from an obstacle the map already has) ends in
// a back-off and a replan. A blocker that moves (a person walking in, or following the robot
// as it backs away: safety.give_way_s) is given way instead: the robot stands still, once a
// block, for up to give_way_s or until the front clears. Every command also passes the sweep guard
// (sonar_safety.h): a turn or arc whose swept rectangular footprint would come within
// safety.sweep_margin_m of a sonar echo, a mapped obstacle cell or a sonar mark is replaced by the
// turn in place, a small move forward or back that frees the turn, the opposite turn, or a stop.
// The stuck clock is not reset by replanning, only by progress or by the robot moving.
//
// Pose tracking (TrackingOptions, scan_tracker.h): before a frame is integrated, its obstacle
// feet are matched against the obstacles mapped so far (live map plus reference); an accepted
// match corrects T_map_odom, and the frame is integrated with the corrected pose, so the map
// stays consistent while the odometry's heading drifts. While localizing, the local map is
// tracked the same way in its own frame (T_local_odom).
//
// Relocalization: with a reference map, every relocalization.period_s of driving the recent
// local map (built in the odom frame) is matched near the current map->odom estimate; a
// confident match corrects T_map_odom (never the odometry). SetPose() does the same by hand.
//
// Thread safety: none. A caller that runs Update() in a background thread (the web server)
// serialises every call (Update, State, Map, SetGoal, ...) with its own mutex.
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "floornav/camera/floor_camera.h"
#include "floornav/core/clock.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/mapping/frame_integrator.h"
#include "floornav/mapping/mapping_options.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/mapping/vote_grid.h"
#include "floornav/nav/navigator_options.h"
#include "floornav/nav/types.h"
#include "floornav/nav/wall_heading.h"
#include "floornav/planning/planner.h"
#include "floornav/robot/robot_base.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::nav {

struct SensorInputs {
  Timestamp now{0};
  robot::Odometry odometry;
  std::optional<robot::SonarScan> sonar;
  std::optional<robot::Frame> frame;
};

// Cost of the last cycle and running counters.
struct NavigatorTimings {
  double segment_ms = 0.0;    // last frame's segmentation
  double integrate_ms = 0.0;  // last frame's integration
  double plan_ms = 0.0;       // last planning (grid composition + C-space update + A*)
  double localize_ms = 0.0;   // last map match
  double track_ms = 0.0;      // last frame's pose tracking (foot points + match)
  double cycle_ms = 0.0;      // the whole last Update()
  std::int64_t cycles = 0;
  std::int64_t frames = 0;
  std::int64_t frames_facing_obstacle = 0;  // frames skipped: an obstacle in the floor reference
  std::int64_t plans = 0;                   // planner queries
  std::int64_t replans = 0;                 // path changes after the first plan of a goal
  std::int64_t sonar_stops = 0;             // times the sonar stopped forward motion
  std::int64_t give_ways = 0;               // times the robot stood still for a mover ahead
  std::int64_t sonar_obstacles = 0;         // obstacles the sonar put into the map
  std::int64_t stalls = 0;  // contacts found by the wheels not moving (stall_time_s)
  std::int64_t recoveries = 0;
  std::int64_t relocalizations = 0;           // corrections applied to T_map_odom
  std::int64_t track_matches = 0;             // frames matched by the pose tracker
  std::int64_t track_accepted = 0;            // ... whose correction was applied
  std::int64_t wall_heading_corrections = 0;  // frames whose heading the walls corrected
  std::int64_t floor_odometry_accepted = 0;   // frames whose motion the floor texture measured
  double floor_odometry_ms = 0.0;             // last frame's floor alignment
};

struct NavigatorState {
  Mode mode = Mode::kIdle;
  Mode resume_mode = Mode::kIdle;  // what kPaused / kRecovering / kLocalizing return to
  std::optional<Point2> goal;      // current goal (frontier target while exploring)
  std::optional<double> goal_yaw_rad;
  Point2 home;
  Pose2 T_map_odom;
  Pose2 T_map_base;
  Pose2 T_odom_base;
  planning::Path path;                   // current path, map frame
  std::vector<Pose2> trajectory;         // estimated poses (map frame), spaced, oldest first
  VelocityCommand command;               // last command returned by Update()
  bool front_blocked = false;            // the sonar stops forward motion now
  double front_clearance_m = 0.0;        // sonar corridor clearance (inf when clear)
  double localization_confidence = 0.0;  // last accepted match, 0 before any
  bool localized = true;                 // false while the start is unknown
  int frontiers = 0;                     // frontier clusters left (explore mode)
  // The exploration's picture ("frontier" strategy): rebuilt when a view is chosen and when the
  // exploration ends, shared (copying the state copies no cells); null before the first view,
  // after a goal or return home, and with "paper".
  std::shared_ptr<const ExplorePicture> exploration;
  double distance_driven_m = 0.0;       // from odometry
  std::uint64_t map_version = 0;        // grows whenever the map changes
  TrackResult last_track;               // the pose tracker's last frame
  WallHeadingResult last_wall_heading;  // the wall-heading reference's last frame
  FloorMotion last_floor_motion;        // the floor odometry's last frame
  std::string status_text;              // one readable line for the operator
  NavigatorTimings timings;
};

class Navigator {
 public:
  // Checks Validate(options) (FLOORNAV_CHECK: validate user input first). The camera must be
  // valid for mapping::FrameIntegrator.
  Navigator(camera::FloorCamera camera, NavigatorOptions options,
            const std::vector<robot::SonarTransducer>& sonar_layout);
  ~Navigator();
  Navigator(Navigator&&) noexcept;
  Navigator& operator=(Navigator&&) noexcept;

  // Plans from the current pose and starts driving (mode kGoTo). Returns the planner's answer:
  // kGoalBlocked (goal inside a known obstacle), kNoPath, kStartBlocked, kInvalidArgument
  // (non-finite goal); the mode is then kFailed (status_text says why). While localizing, the
  // goal is kept and planned once the pose is known (the answer is then an empty path).
  Expected<planning::PlanResult> SetGoal(Point2 goal_map,
                                         std::optional<double> goal_yaw_rad = std::nullopt);
  // Explore with options.explore.strategy; `paper_goal` overrides the unreachable goal.
  void Explore(std::optional<Point2> paper_goal = std::nullopt);
  void Pause();
  void Resume();
  void ReturnHome();
  // Stops and forgets the goal (mode kIdle).
  void Cancel();

  // The map to localize against (e.g. the operator's map, or the map built before).
  void SetReferenceMap(mapping::OccupancyGrid reference);
  bool HasReferenceMap() const;
  // One global match of the recent local map against the reference (kNotLocalized error
  // without a reference); a confident result (kLocalized) is applied to T_map_odom.
  Expected<localization::LocalizationResult> Relocalize();
  // Forget the pose ("kidnapped"): clears the live map and the local map and enters
  // kLocalizing; the current or next goal waits until the robot is localized. Needs a
  // reference map (else nothing happens and false is returned).
  bool LocalizeGlobally();
  // The robot believes it is lost but not carried (a failed goal): the same procedure, but
  // with relocalization.estimate_check a candidate must agree with the current estimate
  // within the drift allowed since the last trusted fix and with the sonar against the
  // reference map; when none is accepted in time the estimate is kept (mode kFailed,
  // localized). Needs a reference map (else false).
  bool RelocalizeFromEstimate();
  // The operator sets the pose: changes map->odom (never odometry); also the home position.
  void SetPose(const Pose2& T_map_base);

  // One control cycle. Never blocks and never throws; bad inputs (a frame of the wrong size,
  // non-finite odometry) are skipped with a status message and a stop command.
  VelocityCommand Update(const SensorInputs& inputs);

  NavigatorState State() const;
  const mapping::VoteGrid& Map() const;
  // The live map merged with the reference map (what the planner sees, before growth).
  mapping::OccupancyGrid MapSnapshot() const;
  const planning::VisibilityPlanner& Planner() const;
  const cv::Mat& LastMask() const;
  const cv::Mat& LastFrame() const;
  const NavigatorOptions& options() const;
  const camera::FloorCamera& camera() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace floornav::nav
