// Visual odometry from the floor texture: how the base moved between two camera frames,
// measured by aligning the floor just ahead of the robot in both.
//
// Why: a differential base's odometry turns ~1% wrong in every turn in place (the wheel base
// is never known exactly) and a navigating robot turns a lot (looking around, recovering, as
// much turning as driving; docs/design-notes-nav.md), and the heading error it leaves rotates
// each new room of the map. The floor right in front of the
// camera is seen at millimetre resolution, and its texture (speckle, carpet, tile grain) moves
// rigidly with the base: aligning it measures the rotation to a small fraction of a degree,
// whatever the walls do.
//
//   frame k-1: gray image -> bird's-eye patch of the floor in base_link (x in [near, far],
//              |y| <= half_width, one sample per cell), where the floor mask says floor
//   frame k:   the same floor points seen from the base's new pose T_prev_cur:
//              p_cur = T_prev_cur^-1 * p_prev -> pixel (the calibrated homography) -> gray
//   -> Gauss-Newton on (x, y, yaw, brightness offset) minimising the photometric difference
//      (Cauchy weights), started at the odometry's motion, with a prior that holds the
//      translation near odometry's (wheel travel is good to a few millimetres per frame; the
//      wheel-base error only spoils the rotation) and leaves the rotation free.
//      Coarse to fine: the fit runs first on coarser patches (cells 2x, 4x, ... larger, sampled
//      from the image pyramid), so that a start 0.02 rad off (the odometry's noise in one frame
//      of a fast turn: 2 cm at the patch) still falls into the right minimum; on the fine patch
//      alone a start more than ~3 cells off can end in a wrong one.
//   -> accepted when enough of the patch is floor in both frames, the fit converged and its
//      residual is small; the caller then replaces the odometry's motion by this one.
//
// A featureless floor (uniform paint, glare) gives a flat cost: the rotation's information
// is too weak (max_yaw_sigma_rad) and the frame is refused, so the pose keeps odometry's.
#pragma once

#include <algorithm>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "floornav/camera/floor_camera.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"

namespace floornav::nav {

struct FloorOdometryOptions {
  bool enabled = true;  // false: the odometry's motion alone
  // The patch of floor in base_link (m). The default camera (0.6 m high, 28 deg down) sees the
  // floor from 0.64 m ahead; near the robot a pixel covers 2-3 mm, so speckle of a centimetre
  // is sharp there.
  double near_m = 0.75;
  double far_m = 1.55;
  double half_width_m = 0.45;
  double cell_m = 0.005;
  double blur_cells = 1.0;  // Gaussian smoothing of both patches (sigma, cells); 0 = none
  int iterations = 10;      // Gauss-Newton iterations at most, per pyramid level
  // Pyramid levels of the coarse-to-fine fit: level k has cells 2^k * cell_m (1: fine only).
  int levels = 3;
  // Translation prior: the odometry's motion per frame is good to this (m); rotation is free.
  double prior_xy_m = 0.004;
  double intensity_sigma = 4.0;      // photometric noise, gray levels (Cauchy scale)
  double min_valid_fraction = 0.35;  // of the patch, floor in both frames
  double max_rms = 12.0;             // gray levels, after the fit
  // The fit's rotation standard deviation (from the photometric information at
  // intensity_sigma) must be below this: a flat (textureless) patch is refused, a textured one
  // passes (docs/design-notes-nav.md).
  double max_yaw_sigma_rad = 0.00025;
  // |measured - odometry| rotation per frame: at most max_yaw_step_still_rad plus
  // max_yaw_step_per_rad of the odometry's own rotation in the frame, and never more than
  // max_yaw_step_rad. The odometry's heading error grows with the turn (wheel-base error,
  // wheel slip); driving straight it is a fraction of a milliradian a frame, so a large
  // "correction" there is a fit pulled by something moving in the patch (a person's feet
  // stepping through it), and a few of them in a row put a goal far off
  // (docs/design-notes-nav.md).
  double max_yaw_step_rad = 0.05;
  double max_yaw_step_still_rad = 0.015;
  double max_yaw_step_per_rad = 0.35;
  double max_xy_step_m = 0.03;  // |measured - odometry| translation per frame
};
Expected<void> Validate(const FloorOdometryOptions& o);

template <class V>
void VisitFields(FloorOdometryOptions& o, V& v) {
  v("enabled", o.enabled);
  v("near_m", o.near_m);
  v("far_m", o.far_m);
  v("half_width_m", o.half_width_m);
  v("cell_m", o.cell_m);
  v("blur_cells", o.blur_cells);
  v("iterations", o.iterations);
  v("levels", o.levels);
  v("prior_xy_m", o.prior_xy_m);
  v("intensity_sigma", o.intensity_sigma);
  v("min_valid_fraction", o.min_valid_fraction);
  v("max_rms", o.max_rms);
  v("max_yaw_sigma_rad", o.max_yaw_sigma_rad);
  v("max_yaw_step_rad", o.max_yaw_step_rad);
  v("max_yaw_step_still_rad", o.max_yaw_step_still_rad);
  v("max_yaw_step_per_rad", o.max_yaw_step_per_rad);
  v("max_xy_step_m", o.max_xy_step_m);
}

struct FloorMotion {
  bool accepted = false;
  Pose2 T_prev_cur;                 // the measured motion (odometry's when not accepted)
  double valid_fraction = 0.0;      // of the patch, floor in both frames
  double rms = 0.0;                 // photometric residual after the fit, gray levels
  double yaw_sigma_rad = 0.0;       // the fit's rotation standard deviation
  double yaw_correction_rad = 0.0;  // measured - odometry
  int iterations = 0;
  const char* reason = "";  // why not accepted
};

class FloorOdometry {
 public:
  // Checks Validate(options) (FLOORNAV_CHECK).
  FloorOdometry(const camera::FloorCamera& camera, const FloorOdometryOptions& options);

  // One frame: `bgr` (CV_8UC3) or gray (CV_8UC1) with its floor mask (CV_8UC1, 255 floor;
  // empty = all floor) and the odometry's motion since the previous frame given to Observe.
  // The first frame (and the one after a refused image) only becomes the reference: not
  // accepted.
  FloorMotion Observe(const cv::Mat& image, const cv::Mat& floor_mask,
                      const Pose2& odometry_prev_cur);

  const FloorOdometryOptions& options() const { return options_; }

  // The largest |measured - odometry| rotation accepted for a frame in which the odometry
  // turned by `odometry_turn_rad` (>= 0).
  double MaxYawStep(double odometry_turn_rad) const {
    return std::min(
        options_.max_yaw_step_rad,
        options_.max_yaw_step_still_rad + options_.max_yaw_step_per_rad * odometry_turn_rad);
  }

 private:
  struct Patch {
    cv::Mat gray;   // CV_32F, rows = x cells (near..far), cols = y cells (left..right)
    cv::Mat valid;  // CV_8U, 1 where the floor was seen
  };
  struct Level {
    double cell_m = 0.0;
    int rows = 0;
    int cols = 0;
  };
  // The gray image's pyramid: images[0] is the image (CV_8U), images[k] its texture halved k
  // times (cv::pyrDown; CV_32F).
  using Pyramid = std::vector<cv::Mat>;
  Pyramid MakePyramid(const cv::Mat& gray) const;
  // Level `k`'s patch of the image seen through T_prev_cur^-1 (identity: the frame's own).
  Patch Sample(const Pyramid& pyramid, const cv::Mat& mask, const Pose2& T_prev_cur, int k) const;
  Point2 CellPoint(const Level& level, int row, int col) const;
  // Gauss-Newton of the current frame against prev_patches_, from the odometry's motion,
  // coarsest level first.
  void Align(const Pyramid& pyramid, const cv::Mat& mask, const Pose2& odometry,
             FloorMotion& out) const;
  bool FitLevel(int k, const Pyramid& pyramid, const cv::Mat& mask, const Pose2& W_odometry,
                Pose2& W, double& offset, FloorMotion& out) const;

  camera::FloorCamera camera_;
  FloorOdometryOptions options_;
  std::optional<camera::LensDistortion> lens_;  // camera_.lens, read once
  std::vector<Level> levels_;                   // [0] = the fine patch
  std::vector<Patch> prev_patches_;             // the previous frame's patch at every level
  bool have_prev_ = false;
};

}  // namespace floornav::nav
