// The paper's reduced calibration (§2), as two fits on detected target points.
//
// Phase 1 (image -> floor): the homography H_image_floor from a target of known size only. The
// first view fixes the floor frame F (its point 0 at the origin, its first edge along x). The
// initial H is the DLT least-squares fit to that first target; the refinement
// (Levenberg-Marquardt) then minimises, over every view, the squared difference between the
// floor length of each known segment (sides and diagonals) and its true length. The target may
// lie anywhere in the other views: only its size is known. Each view at a new floor position
// adds constraints, so H is fitted over the whole area the views cover, not just one square.
// The "reprojection" method adds a final polish of the pixel error with one floor pose per view
// (the maximum-likelihood fit under pixel noise).
//
// Phase 2 (floor -> robot): T_base_floor (alpha, dx, dy) from views of one target lying still,
// taken at several odometry poses. Each view's points, mapped through H^-1, T and the odometry
// pose, must land on the same odom-frame points; the paper's search over parameter cells
// (refining around the best cells) minimises their spread, and a least-squares polish follows.
//
// Odometry heading is the weak input: (dx, dy) come from the centre of the robot's rotations,
// so a rotation read 5% wrong moves them by 5% of the target's distance, and alpha comes from
// the direction of the straight moves, so a heading error accumulated before a move turns
// alpha by several times that error. With heading = "target" (the default) each view's heading
// relative to the first is instead measured by the camera: the target lies still, so its
// rotation in F is exactly minus the robot's. Odometry then supplies the translations between
// consecutive views (each turned by the heading correction at mid-motion), which are accurate
// over the short moves of a calibration: rotations in place and straight moves, each between
// two views; the polish refines the step lengths too, odometry's distance error as their
// prior. A robust refit drops views that disagree with the others, and a set
// whose spread stays large is rejected with the worst view named.
//
// Pixels given to these functions are already undistorted when a lens model is used.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "floornav/camera/target.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"

namespace floornav::camera {

struct Phase1Options {
  // "lengths": the paper's segment-length refinement only; "reprojection": the lengths fit,
  // then a pixel-error polish with one target pose per view (same floor frame).
  std::string method = "reprojection";
  int max_iterations = 200;
};

template <class V>
void VisitFields(Phase1Options& o, V& v) {
  v("method", o.method);
  v("max_iterations", o.max_iterations);
}
Expected<void> Validate(const Phase1Options& o);

struct SegmentResidual {
  int view = 0;
  int from = 0;
  int to = 0;
  double true_m = 0;
  double error_mm = 0;  // fitted floor length minus true length
};

struct Phase1Result {
  Eigen::Matrix3d H_image_floor = Eigen::Matrix3d::Identity();  // F -> pixel, ||H|| = 1
  std::vector<SegmentResidual> segments;
  double segment_rms_mm = 0;
  double segment_max_mm = 0;
  // Pixel error of the ideal target (best rigid placement in F) projected through H.
  double reprojection_rms_px = 0;
  double reprojection_max_px = 0;
  std::vector<double> view_reprojection_rms_px;
  std::vector<Pose2> T_floor_target;   // pose of each view's target in F (view 0: identity)
  double dlt_reprojection_rms_px = 0;  // the first view's DLT fit alone, for comparison
  int iterations = 0;
};

// views_px[k]: view k's target points in ModelPoints order (undistorted pixels).
// Errors: kInvalidArgument (no views, wrong point count, non-finite pixels),
// kIllPosed (duplicate or collinear points, a degenerate fit), kNotConverged.
Expected<Phase1Result> CalibrateFloor(const TargetDescription& target,
                                      const std::vector<std::vector<Point2>>& views_px,
                                      const Phase1Options& options = {});

// The DLT (normalised, least squares) homography from model points to pixels, for tests and the
// first guess. kIllPosed for fewer than 4 points or a degenerate configuration.
Expected<Eigen::Matrix3d> FitHomographyDlt(const std::vector<Point2>& model,
                                           const std::vector<Point2>& pixels);
// RMS pixel distance between H * model and pixels.
double ReprojectionRmsPx(const Eigen::Matrix3d& H_image_model, const std::vector<Point2>& model,
                         const std::vector<Point2>& pixels);

struct Phase2Options {
  // Search box for the translation (m); alpha always spans the full turn.
  double max_offset_m = 2.0;
  int cells_per_axis = 12;
  int search_levels = 8;
  int search_branches = 6;  // best coarse cells refined independently
  // Views whose yaws span less than this cannot determine (dx, dy): kIllPosed.
  double min_rotation_deg = 10.0;
  bool polish = true;
  // Where the views' headings come from. "camera" (default): each view's turn since view 0
  // as the camera measures it (the target's rotation in F), odometry for the translations.
  // "odometry": the paper, odometry poses as given.
  std::string heading = "camera";
  // "camera": a view whose measured turn differs from odometry's by more than this (deg)
  // means the target moved or was mistaken: kIllPosed naming the view.
  double max_heading_disagreement_deg = 10.0;
  // The polish also fits the length of every step between consecutive views that moved,
  // with odometry's distance error (one sigma, relative to the floor points' noise) as prior.
  bool refine_step_lengths = true;
  double odometry_distance_sigma_m_per_sqrt_m = 0.01;
  double point_sigma_mm = 1.0;
  // Robust refit: each view is left out in turn; a view whose absence divides the others'
  // spread by more than outlier_factor (against leaving out a typical view) and which lies
  // more than outlier_min_mm from their consensus is dropped, at most max_dropped_views and
  // keeping 4 views.
  double outlier_factor = 2.0;
  double outlier_min_mm = 3.0;
  int max_dropped_views = 2;
  // A result whose RMS point spread across the (kept) views exceeds this (mm) is rejected
  // (kIllPosed) instead of returned: the views do not agree on one target position.
  double max_spread_mm = 15.0;
};

template <class V>
void VisitFields(Phase2Options& o, V& v) {
  v("max_offset_m", o.max_offset_m);
  v("cells_per_axis", o.cells_per_axis);
  v("search_levels", o.search_levels);
  v("search_branches", o.search_branches);
  v("min_rotation_deg", o.min_rotation_deg);
  v("polish", o.polish);
  v("heading", o.heading);
  v("max_heading_disagreement_deg", o.max_heading_disagreement_deg);
  v("refine_step_lengths", o.refine_step_lengths);
  v("odometry_distance_sigma_m_per_sqrt_m", o.odometry_distance_sigma_m_per_sqrt_m);
  v("point_sigma_mm", o.point_sigma_mm);
  v("outlier_factor", o.outlier_factor);
  v("outlier_min_mm", o.outlier_min_mm);
  v("max_dropped_views", o.max_dropped_views);
  v("max_spread_mm", o.max_spread_mm);
}
Expected<void> Validate(const Phase2Options& o);

// One phase 2 view: the odometry pose and the target points in the floor frame F (phase 1's
// H^-1 applied to the detected pixels), in ModelPoints order of that view's detection.
struct RobotView {
  Pose2 T_odom_base;
  std::vector<Point2> points_floor;
};

struct Phase2Result {
  Pose2 T_base_floor;  // yaw_rad = alpha, (x, y) = (dx, dy)
  // Per target point: RMS distance (mm) of its odom-frame positions to their mean.
  std::vector<double> point_spread_mm;
  double spread_rms_mm = 0;
  double spread_max_mm = 0;  // largest single distance to the mean
  double rotation_span_deg = 0;
  // One-sigma uncertainties from the polish's Jacobian and residual.
  double alpha_sigma_deg = 0;
  double dx_sigma_mm = 0;
  double dy_sigma_mm = 0;
  Point2 target_odom;  // the target's point 0 in the odom frame
  // Per view: RMS distance (mm) of its points to the consensus (dropped views included).
  std::vector<double> view_spread_mm;
  // Per view: the camera's heading minus odometry's, relative to view 0 (deg; zeros with
  // heading = "odometry"), and the fitted length of the step from the previous view minus
  // odometry's (mm; zeros without refine_step_lengths).
  std::vector<double> heading_correction_deg;
  std::vector<double> step_length_correction_mm;
  std::vector<int> dropped_views;  // views left out by the robust refit
};

// symmetries: Symmetries(target), the re-orderings allowed between views.
// Views are in the order taken (heading = "target" chains the translations between
// consecutive views). Errors: kInvalidArgument (fewer than 2 views, point counts differ,
// non-finite), kIllPosed (too little rotation between views, degenerate geometry, a target
// that turned differently from the robot, views that disagree by more than max_spread_mm).
Expected<Phase2Result> CalibrateRobot(const std::vector<RobotView>& views,
                                      const std::vector<std::vector<int>>& symmetries,
                                      const Phase2Options& options = {});

}  // namespace floornav::camera
