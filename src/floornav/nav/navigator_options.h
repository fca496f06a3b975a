// The navigator's options: its own tunables (the `nav` section of floornav's configuration)
// and the modules' options it passes down. A header of its own so that configuration code
// (app/config.h, eval/run_config.h) does not rebuild when the navigator's class changes.
#pragma once

#include "floornav/core/error.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/mapping/mapping_options.h"
#include "floornav/nav/explorer.h"
#include "floornav/nav/floor_odometry.h"
#include "floornav/nav/path_follower.h"
#include "floornav/nav/pose_corrector.h"
#include "floornav/nav/recovery.h"
#include "floornav/nav/relocalizer.h"
#include "floornav/nav/replan_options.h"
#include "floornav/nav/scan_tracker.h"
#include "floornav/nav/sonar_safety.h"
#include "floornav/nav/wall_heading.h"
#include "floornav/planning/planner.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::nav {

// The navigator's own tunables (the `nav` section of floornav's configuration).
struct NavigatorTuning {
  // The robot the planner plans for: these override planning.robot_width_m and
  // planning.safety_margin_m. Visibility-graph paths touch the grown obstacles' corners, so the
  // margin is what keeps the body clear while it follows the path and turns in place. In
  // floornav's configuration robot_width_m is derived from the robot model (app/config.h).
  double robot_width_m = 0.5;
  double safety_margin_m = 0.08;
  // Overrides planning.unknown_cost (the planner plans through unknown space as free).
  double unknown_cost = 1.0;
  FollowerOptions follower;
  SafetyOptions safety;
  ReplanOptions replanning;
  RecoveryOptions recovery;
  RelocalizationOptions relocalization;
  ExploreOptions explore;
  TrackingOptions tracking;             // per-frame pose tracking against the map being built
  WallHeadingOptions wall_heading;      // per-frame heading from the walls' directions
  FloorOdometryOptions floor_odometry;  // frame-to-frame motion from the floor texture
  GyroFusionOptions gyro;               // a yaw-rate gyro with the wheels, when the robot has one
  double frame_min_period_s = 0.0;      // frames closer than this to the last one are skipped
  // A frame whose floor reference (vision.patch_*, and with the colour model its floor strip:
  // the image bottom) the sonar finds an obstacle in (front clearance below the reference's far
  // edge on the floor, 0.65 m with the simulated camera) is neither integrated nor matched:
  // segmentation takes that reference for floor, so the obstacle becomes "floor" (free votes
  // behind a wall) and the feet lie behind it.
  bool skip_frames_facing_obstacle = true;
  // Each sonar scan clears the live map inside its cones (free votes up to
  // sonar_clearing_gap_m short of the echo, at most mapping.sonar.free_limit_m away; no
  // occupied votes). It removes what the camera mapped and is no longer there: a person who
  // walked through a door leaves obstacle votes in it, and the planner would go round. Unused
  // when mapping.use_sonar votes the sonar in fully.
  bool sonar_clearing = true;
  double sonar_clearing_gap_m = 0.1;
  double trajectory_spacing_m = 0.05;  // a trajectory point every this much travel (or 0.2 rad)
  double goal_timeout_s = 0.0;         // 0 = none; else a goal fails after this long
};
Expected<void> Validate(const NavigatorTuning& o);

template <class V>
void VisitFields(NavigatorTuning& o, V& v) {
  v("robot_width_m", o.robot_width_m);
  v("safety_margin_m", o.safety_margin_m);
  v("unknown_cost", o.unknown_cost);
  v("follower", o.follower);
  v("safety", o.safety);
  v("replanning", o.replanning);
  v("recovery", o.recovery);
  v("relocalization", o.relocalization);
  v("explore", o.explore);
  v("tracking", o.tracking);
  v("wall_heading", o.wall_heading);
  v("floor_odometry", o.floor_odometry);
  v("gyro", o.gyro);
  v("frame_min_period_s", o.frame_min_period_s);
  v("skip_frames_facing_obstacle", o.skip_frames_facing_obstacle);
  v("sonar_clearing", o.sonar_clearing);
  v("sonar_clearing_gap_m", o.sonar_clearing_gap_m);
  v("trajectory_spacing_m", o.trajectory_spacing_m);
  v("goal_timeout_s", o.goal_timeout_s);
}

// Everything the navigator needs: its tunables plus the options it passes down to the modules.
struct NavigatorOptions : NavigatorTuning {
  vision::SegmentationOptions vision;
  mapping::MappingOptions mapping;
  planning::PlannerOptions planning;  // robot_width_m / safety_margin_m come from the tuning
  localization::LocalizerOptions localization;
};
// Validates every section (the modules' own Validate included); kConfig naming the field.
Expected<void> Validate(const NavigatorOptions& o);

template <class V>
void VisitFields(NavigatorOptions& o, V& v) {
  VisitFields(static_cast<NavigatorTuning&>(o), v);
  v("vision", o.vision);
  v("mapping", o.mapping);
  v("planning", o.planning);
  v("localization", o.localization);
}

// The options from floornav's configuration sections.
NavigatorOptions MakeNavigatorOptions(const NavigatorTuning& nav,
                                      const vision::SegmentationOptions& vision,
                                      const mapping::MappingOptions& mapping,
                                      const planning::PlannerOptions& planning,
                                      const localization::LocalizerOptions& localization);

}  // namespace floornav::nav
