// Heading from the building's wall directions: an absolute heading reference while mapping.
//
// The per-frame tracker (scan_tracker.h) matches each frame against the map built so far, so a
// slow heading drift (an uncalibrated base turns ~0.015 rad per metre of straight travel) is
// absorbed into the map as it grows: a corridor mapped at 0.2 rad off looks perfectly
// consistent to it. Buildings, though, keep their walls at a few fixed directions. This is the
// paper's wall-angle idea (its localization matches the local map's wall-angle histogram with
// the known map's) applied to every frame against the directions learnt at the start:
//
//   foot points of one frame (base_link, in column order)
//   -> straight runs (split at gaps, then at corners by the map vectorizer's split-and-merge,
//      total-least-squares line per run: localization::SplitAndMerge, FitSegment)
//   -> the first runs, seen while the start pose is still good, fix the wall axis: the
//      length-weighted circular mean of 4*angle (walls at right angles share one axis), or
//      among clutter the angle that most of their length agrees with (lock_on_inliers)
//   -> later runs within max_deviation_rad of the axis (mod 90 deg) measure the heading error;
//      a small fraction of it (gain, at most max_step_rad) is corrected per frame.
//
// Walls that are not at right angles to the axis lie outside max_deviation_rad and are
// ignored; a world whose first walls do not agree on one axis (no 70% majority) never locks
// and gets no correction (the tracker alone, as before).
#pragma once

#include <optional>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"

namespace floornav::nav {

struct WallHeadingOptions {
  // On by default: it reaches more goals than without (docs/design-notes-nav.md).
  bool enabled = true;
  double max_point_range_m = 3.0;  // farther foot points are too coarse for angles
  double max_gap_m = 0.2;          // consecutive feet farther apart break a run
  double split_distance_m = 0.03;  // a run bends (a corner) where a point is this far off
  double min_run_m = 0.6;          // shorter runs are not walls
  int min_run_points = 8;
  double max_run_rms_m = 0.015;       // a run's points about its fitted line
  double lock_length_m = 6.0;         // metres of runs that fix the axis
  double lock_max_spread_rad = 0.04;  // their spread about the axis (else keep learning)
  double lock_window_m = 20.0;        // runs seen after this much learning never lock
  // When the runs' spread is too wide (clutter: desks, chairs, the scan artefacts of a real
  // map), lock on the angle that the most run length agrees with (within
  // lock_max_spread_rad) once that is lock_length_m or more and at least
  // lock_min_inlier_fraction of all the learnt length. false: the spread test alone.
  bool lock_on_inliers = true;
  double lock_min_inlier_fraction = 0.7;
  double max_deviation_rad = 0.1;  // runs farther off the axis are other walls
  double gain = 0.1;               // fraction of a frame's heading error corrected
  double max_step_rad = 0.01;      // largest correction per frame
  // Also correct while a reference map is set (the kidnapped phase, where the reference's
  // walls already hold the heading through the pose tracker).
  bool with_reference_map = false;
};
Expected<void> Validate(const WallHeadingOptions& o);

template <class V>
void VisitFields(WallHeadingOptions& o, V& v) {
  v("enabled", o.enabled);
  v("max_point_range_m", o.max_point_range_m);
  v("max_gap_m", o.max_gap_m);
  v("split_distance_m", o.split_distance_m);
  v("min_run_m", o.min_run_m);
  v("min_run_points", o.min_run_points);
  v("max_run_rms_m", o.max_run_rms_m);
  v("lock_length_m", o.lock_length_m);
  v("lock_max_spread_rad", o.lock_max_spread_rad);
  v("lock_window_m", o.lock_window_m);
  v("lock_on_inliers", o.lock_on_inliers);
  v("lock_min_inlier_fraction", o.lock_min_inlier_fraction);
  v("max_deviation_rad", o.max_deviation_rad);
  v("gain", o.gain);
  v("max_step_rad", o.max_step_rad);
  v("with_reference_map", o.with_reference_map);
}

// A straight run of foot points: its fitted line's direction (radians, in the points' frame,
// in (-pi/2, pi/2]), length along the line and residual.
struct WallRun {
  double angle_rad = 0.0;
  double length_m = 0.0;
  int points = 0;
  double rms_m = 0.0;
};

// The straight runs of `points` (in the order given: neighbours along the image row), those
// passing min_run_m, min_run_points and max_run_rms_m only.
std::vector<WallRun> FindWallRuns(const std::vector<Point2>& points,
                                  const WallHeadingOptions& options);

struct WallHeadingResult {
  bool locked = false;          // the axis is known
  int runs = 0;                 // straight runs in this frame
  int used = 0;                 // of them, near the axis (measured the heading)
  double error_rad = 0.0;       // the frame's estimated heading error (estimate - truth)
  double correction_rad = 0.0;  // add to the heading (rotate about base_link)
};

class WallHeading {
 public:
  // Checks Validate(options) (FLOORNAV_CHECK).
  explicit WallHeading(const WallHeadingOptions& options);

  // One frame's foot points (base_link, column order) at the estimated pose T_map_base.
  WallHeadingResult Observe(const std::vector<Point2>& points_base, const Pose2& T_map_base);

  // The wall axis in the map frame, in [0, pi/2), once locked.
  std::optional<double> axis_rad() const { return axis_; }

 private:
  // The axis the most learnt run length agrees with, if it passes the inlier test.
  std::optional<double> InlierAxis() const;

  WallHeadingOptions options_;
  std::optional<double> axis_;
  double sum_cos_ = 0.0, sum_sin_ = 0.0, sum_length_ = 0.0;
  struct LearntRun {
    double angle_rad;  // map frame, modulo a quarter turn
    double length_m;
    double weighted_cos4, weighted_sin4;  // length_m * cos / sin of 4 * angle_rad
  };
  std::vector<LearntRun> learnt_;  // lock_on_inliers only
};

}  // namespace floornav::nav
