// Pose tracking while mapping: each frame's obstacle feet matched against the map built so far.
//
// Without it the odometry's heading drift (an uncalibrated base drifts with every metre and
// every turn in place) rotates each new room against the old ones and the vote grid warps. With
// it, every frame:
//
//   mask -> the foot of each image column (FrameIntegrator::FindFeet) -> floor points in
//   base_link (obstacle bases, precise to a few cm near the robot)
//   obstacle cells of the map near the robot (live votes, plus a reference map when given)
//   -> distance transform (a likelihood field; distances clamped at field_max_m)
//   -> Gauss-Newton on the predicted pose (odometry * the current map->odom), robust weights,
//      and a prior that keeps the prediction where the match is flat (a corridor's length)
//   -> accepted only when enough points agree and the correction is small; the caller then
//      corrects map->odom and integrates the frame with the corrected pose.
//
// The prior is what makes the tracker safe: a direction the map does not constrain keeps the
// odometry estimate, a well-constrained one (two walls at an angle, a wall seen edge-on) follows
// the map. Cost: one small distance transform (the window around the visible points) and a few
// hundred bilinear lookups per iteration; well under a millisecond.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "floornav/camera/floor_camera.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/frame_integrator.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/mapping/vote_grid.h"

namespace floornav::nav {

struct TrackingOptions {
  bool enabled = true;             // false: the map is built with the odometry pose alone
  bool local_map = true;           // also track the local map while localizing (kidnapped)
  int column_step = 3;             // every this many image columns gives one foot point
  double max_point_range_m = 3.5;  // foot points farther from base_link are not matched
  double field_max_m = 0.25;       // points farther than this from a map obstacle are outliers
  double point_sigma_m = 0.03;     // a foot point's standard deviation against the map
  double robust_scale_m = 0.04;    // Cauchy weight scale of the point residuals
  double inlier_m = 0.08;          // after the match, points this close count as inliers
  int min_points = 25;             // fewer foot points: no match
  int min_inliers = 20;            // fewer inliers: the correction is refused
  double min_inlier_fraction = 0.4;
  double prior_xy_m = 0.003;    // the prediction's standard deviation per frame: odometry
  double prior_yaw_rad = 0.01;  // travel is good, feet carry cm-size range biases
  // The prediction's yaw standard deviation when the floor odometry measured the frame's
  // motion (FloorOdometryOptions; good to ~0.0003 rad per frame).
  double prior_yaw_measured_rad = 0.002;
  double max_step_m = 0.15;  // a larger correction in one frame is refused
  double max_step_yaw_rad = 0.08;
  // ... unless this many frames in a row propose it (each correction, in base_link, within
  // large_agree_m and large_agree_yaw_rad of the previous frame's); 0: never. Without it a
  // heading error past max_step_yaw_rad (made in a turn the tracker could not follow, a person
  // at the bumper) is never corrected again (docs/design-notes-nav.md).
  int large_correction_frames = 3;
  double large_agree_m = 0.05;
  double large_agree_yaw_rad = 0.02;
  // A frame the map does not explain (too few inliers) is matched again with the field, the
  // robust scale and the prior this many times wider, then refined about that result (1: no
  // second search). The normal field's 0.25 m is a heading error of 0.08 rad at 3 m: past it
  // no foot point is near its wall and the tracker never finds its way back.
  double wide_search_scale = 3.0;
  // Both recoveries (large_correction_frames, wide_search_scale) run only against a reference
  // map unless this is set: against the map being built, a wide match or a large correction
  // more often pulls the heading onto the wrong wall (docs/design-notes-nav.md).
  bool recover_without_reference = false;
  int iterations = 8;
  // Frames taken while the base turns faster than this are not matched while mapping without
  // a reference map (0: all are). In a fast turn in place each frame sweeps onto walls the map
  // has barely seen, and the match can turn the heading more than odometry alone would. Off by
  // default: skipping them helps mapping runs but spoils the demo's relocalization
  // (docs/design-notes-nav.md).
  // Frames whose motion the floor odometry measured are matched at any rate.
  double max_turn_rate_radps = 0.0;
  // (Frames taken while an obstacle is at the bumper, or while the robot waits for one to go,
  // are never matched: most often a person, in no map, filling the view; matching its feet
  // turns the heading, and the pose error causes collisions (docs/design-notes-nav.md).)
  // No match either while the robot turns in place with the sonar seeing an obstacle within
  // this of the front bumper (0: off). Facing a wall that close, the floor segmentation's
  // reference patch at the image bottom holds wall, and the feet it gives lie behind the wall:
  // turning in place there, matching them turns the heading wrong. Off by default: it helps
  // mapping runs, but the demo's survey then maps a door too narrow and the kidnapped robot
  // seldom reaches its goal (docs/design-notes-nav.md).
  double min_front_clearance_m = 0.0;
};
Expected<void> Validate(const TrackingOptions& o);

template <class V>
void VisitFields(TrackingOptions& o, V& v) {
  v("enabled", o.enabled);
  v("local_map", o.local_map);
  v("column_step", o.column_step);
  v("max_point_range_m", o.max_point_range_m);
  v("field_max_m", o.field_max_m);
  v("point_sigma_m", o.point_sigma_m);
  v("robust_scale_m", o.robust_scale_m);
  v("inlier_m", o.inlier_m);
  v("min_points", o.min_points);
  v("min_inliers", o.min_inliers);
  v("min_inlier_fraction", o.min_inlier_fraction);
  v("prior_xy_m", o.prior_xy_m);
  v("prior_yaw_rad", o.prior_yaw_rad);
  v("prior_yaw_measured_rad", o.prior_yaw_measured_rad);
  v("max_step_m", o.max_step_m);
  v("max_step_yaw_rad", o.max_step_yaw_rad);
  v("wide_search_scale", o.wide_search_scale);
  v("large_correction_frames", o.large_correction_frames);
  v("recover_without_reference", o.recover_without_reference);
  v("large_agree_m", o.large_agree_m);
  v("large_agree_yaw_rad", o.large_agree_yaw_rad);
  v("iterations", o.iterations);
  v("max_turn_rate_radps", o.max_turn_rate_radps);
  v("min_front_clearance_m", o.min_front_clearance_m);
}

// TrackResult::reason of a match refused only because its correction exceeds max_step_m or
// max_step_yaw_rad (the navigator may still take it: large_correction_frames).
inline constexpr char kCorrectionTooLarge[] = "correction too large";

struct TrackResult {
  bool accepted = false;
  Pose2 T_map_base;                 // the corrected pose (the prediction when not accepted)
  Pose2 proposed;                   // the match's pose, accepted or not (the prediction when
                                    // no match was made)
  int points = 0;                   // foot points matched
  int inliers = 0;                  // within inlier_m after the match
  double rms_m = 0.0;               // inliers' residual
  double correction_m = 0.0;        // |corrected - predicted|
  double correction_yaw_rad = 0.0;  // corrected - predicted heading (signed)
  const char* reason = "";          // why not accepted
};

class ScanTracker {
 public:
  // Checks Validate(options) (FLOORNAV_CHECK). The camera must match the integrator.
  ScanTracker(const camera::FloorCamera& camera, const TrackingOptions& options);

  // The obstacle feet of a mask in base_link (blind columns and feet out of range skipped).
  std::vector<Point2> FootPoints(const cv::Mat& floor_mask,
                                 const mapping::FrameIntegrator& integrator) const;

  // Matches base_link points against the obstacles near `predicted`: those of `reference`
  // (which must have the map's resolution; may be null) wherever it knows a cell, those of
  // `map` elsewhere. Never fails: a refused match says why.
  // `motion_measured`: the prediction's motion since the last frame was measured on the floor
  // (prior_yaw_measured_rad instead of prior_yaw_rad).
  // `wide_search`: a frame the map explains too little of is searched again wider
  // (wide_search_scale).
  TrackResult Match(const std::vector<Point2>& points_base, const Pose2& predicted,
                    const mapping::VoteGrid& map, const mapping::OccupancyGrid* reference,
                    bool motion_measured = false, bool wide_search = true) const;

  const TrackingOptions& options() const { return options_; }

 private:
  // Whether `inliers` of `points` foot points are enough to trust a match (min_inliers and
  // min_inlier_fraction).
  bool Enough(int inliers, int points) const;
  // Fills the verdict of `result` on the match's pose `corrected`: why it is refused, or
  // accepted as T_map_base.
  void Judge(const Pose2& corrected, int inliers, double rms_m, const Pose2& predicted,
             TrackResult& result) const;

  camera::FloorCamera camera_;
  TrackingOptions options_;
  int width_ = 0;
  int height_ = 0;
};

}  // namespace floornav::nav
