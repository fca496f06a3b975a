#include "floornav/nav/floor_odometry.h"

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "floornav/core/check.h"
#include "floornav/nav/internal/options_check.h"

namespace floornav::nav {

Expected<void> Validate(const FloorOdometryOptions& o) {
  if (auto ok =
          detail::RequirePositive("floor_odometry", {{o.near_m, "near_m"},
                                                     {o.cell_m, "cell_m"},
                                                     {o.half_width_m, "half_width_m"},
                                                     {o.prior_xy_m, "prior_xy_m"},
                                                     {o.intensity_sigma, "intensity_sigma"},
                                                     {o.max_rms, "max_rms"},
                                                     {o.max_yaw_sigma_rad, "max_yaw_sigma_rad"},
                                                     {o.max_yaw_step_rad, "max_yaw_step_rad"},
                                                     {o.max_xy_step_m, "max_xy_step_m"}});
      !ok)
    return ok;
  if (!(o.far_m > o.near_m) || !std::isfinite(o.far_m))
    return MakeError(ErrorCode::kConfig, "floor_odometry.far_m must be > near_m");
  const double rows = (o.far_m - o.near_m) / o.cell_m, cols = 2 * o.half_width_m / o.cell_m;
  if (rows < 8 || cols < 8 || rows * cols > 4e6)
    return MakeError(ErrorCode::kConfig,
                     "floor_odometry: the patch must have 8 to 2000 cells a side (now {:.0f} x "
                     "{:.0f}); change cell_m",
                     rows, cols);
  if (!(o.blur_cells >= 0) || !std::isfinite(o.blur_cells))
    return MakeError(ErrorCode::kConfig, "floor_odometry.blur_cells must be >= 0");
  if (o.iterations < 1)
    return MakeError(ErrorCode::kConfig, "floor_odometry.iterations must be >= 1");
  const double coarse = std::ldexp(1.0, std::max(0, o.levels - 1));
  if (o.levels < 1 || o.levels > 6 || rows / coarse < 8 || cols / coarse < 8)
    return MakeError(ErrorCode::kConfig,
                     "floor_odometry.levels must be 1 to 6, with 8 cells a side or more at the "
                     "coarsest level (now {})",
                     o.levels);
  if (!(o.min_valid_fraction > 0 && o.min_valid_fraction <= 1))
    return MakeError(ErrorCode::kConfig, "floor_odometry.min_valid_fraction must be in (0, 1]");
  return {};
}

FloorOdometry::FloorOdometry(const camera::FloorCamera& camera, const FloorOdometryOptions& options)
    : camera_(camera), options_(options) {
  FLOORNAV_CHECK(Validate(options_).has_value());
  for (int k = 0; k < options_.levels; ++k) {
    Level level;
    level.cell_m = std::ldexp(options_.cell_m, k);
    level.rows = static_cast<int>(std::lround((options_.far_m - options_.near_m) / level.cell_m));
    level.cols = static_cast<int>(std::lround(2 * options_.half_width_m / level.cell_m));
    levels_.push_back(level);
  }
}

Point2 FloorOdometry::CellPoint(const Level& level, int row, int col) const {
  return {options_.near_m + (row + 0.5) * level.cell_m,
          options_.half_width_m - (col + 0.5) * level.cell_m};
}

FloorOdometry::Pyramid FloorOdometry::MakePyramid(const cv::Mat& gray) const {
  // Coarse levels keep the texture only (the image minus its blur): shading and highlights,
  // which move with the camera rather than with the floor, would otherwise dominate what is
  // left of it. Done once per frame here rather than on every sampled patch.
  Pyramid pyramid{gray};
  cv::Mat smooth = gray;  // the previous level, before the texture filter
  for (int k = 1; k < options_.levels; ++k) {
    cv::Mat half, low;
    cv::pyrDown(smooth, half);
    cv::GaussianBlur(half, low, cv::Size(0, 0), 3.0);
    pyramid.push_back(half - low);
    smooth = half;
  }
  return pyramid;
}

FloorOdometry::Patch FloorOdometry::Sample(const Pyramid& pyramid, const cv::Mat& mask,
                                           const Pose2& T_prev_cur, int k) const {
  const Level& level = levels_[static_cast<std::size_t>(k)];
  const cv::Mat& gray = pyramid[static_cast<std::size_t>(k)];
  // pixel ~ H_image_floor * T_floor_base * T_cur_prev * p_prev: one homography per call. A
  // full-resolution pixel p is (p + 0.5) / 2^k - 0.5 in pyramid image k.
  const Pose2 T_floor_prev = Inverse(camera_.T_base_floor) * Inverse(T_prev_cur);
  const double c = std::cos(T_floor_prev.yaw_rad), s = std::sin(T_floor_prev.yaw_rad);
  Eigen::Matrix3d T;
  T << c, -s, T_floor_prev.x, s, c, T_floor_prev.y, 0, 0, 1;
  const Eigen::Matrix3d M = camera_.H_image_floor * T;
  const double scale = std::ldexp(1.0, -k), shift = 0.5 * scale - 0.5;
  cv::Mat map_x(level.rows, level.cols, CV_32F), map_y(level.rows, level.cols, CV_32F);
  Patch patch;
  patch.valid = cv::Mat::zeros(level.rows, level.cols, CV_8U);
  const int w = gray.cols, h = gray.rows;
  const bool all_floor = mask.empty();
  // Along a patch row only y changes: the homogeneous pixel moves by a constant step.
  const Eigen::Vector3d step = -level.cell_m * M.col(1);
  for (int r = 0; r < level.rows; ++r) {
    float* mx = map_x.ptr<float>(r);
    float* my = map_y.ptr<float>(r);
    std::uint8_t* ok = patch.valid.ptr<std::uint8_t>(r);
    const Point2 p0 = CellPoint(level, r, 0);
    Eigen::Vector3d q = M * Eigen::Vector3d(p0.x, p0.y, 1.0);
    for (int col = 0; col < level.cols; ++col, q += step) {
      mx[col] = my[col] = -1.0f;
      if (!(q.z() > 1e-12)) continue;
      Point2 pixel{q.x() / q.z(), q.y() / q.z()};
      if (camera_.lens) pixel = camera::DistortPixel(*camera_.lens, pixel);
      const Point2 at{pixel.x * scale + shift, pixel.y * scale + shift};
      if (!(at.x >= 1 && at.x <= w - 2 && at.y >= 1 && at.y <= h - 2)) continue;
      mx[col] = static_cast<float>(at.x);
      my[col] = static_cast<float>(at.y);
      ok[col] = all_floor || mask.ptr<std::uint8_t>(static_cast<int>(
                                 pixel.y + 0.5))[static_cast<int>(pixel.x + 0.5)] > 127;
    }
  }
  cv::remap(gray, patch.gray, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  // (Coarse levels are smooth already: cv::pyrDown.)
  if (k == 0 && options_.blur_cells > 0)
    cv::GaussianBlur(patch.gray, patch.gray, cv::Size(0, 0), options_.blur_cells);
  return patch;
}

FloorMotion FloorOdometry::Observe(const cv::Mat& image, const cv::Mat& floor_mask,
                                   const Pose2& odometry_prev_cur) {
  FloorMotion out;
  out.T_prev_cur = odometry_prev_cur;
  cv::Mat gray;
  if (image.empty() || (image.type() != CV_8UC3 && image.type() != CV_8UC1) ||
      image.cols != camera_.width_px || image.rows != camera_.height_px ||
      (!floor_mask.empty() &&
       (floor_mask.type() != CV_8UC1 || floor_mask.size() != image.size()))) {
    have_prev_ = false;
    out.reason = "image or mask does not match the camera";
    return out;
  }
  if (image.type() == CV_8UC3)
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else
    gray = image;
  gray.convertTo(gray, CV_32F);
  const Pyramid pyramid = MakePyramid(gray);
  if (!have_prev_)
    out.reason = "first frame";
  else if (!IsFinite(odometry_prev_cur))
    out.reason = "odometry is not finite";
  else
    Align(pyramid, floor_mask, odometry_prev_cur, out);
  prev_patches_.clear();
  for (int k = 0; k < options_.levels; ++k)
    prev_patches_.push_back(Sample(pyramid, floor_mask, Pose2{}, k));
  have_prev_ = true;
  return out;
}

// Gauss-Newton iterations on pyramid level k, from W (updated in place). False when the fit
// must stop: too little floor, or a singular system (out.reason says which). The statistics in
// `out` are those of the last iteration.
bool FloorOdometry::FitLevel(int k, const Pyramid& pyramid, const cv::Mat& mask,
                             const Pose2& W_odometry, Pose2& W, double& offset,
                             FloorMotion& out) const {
  const Level& level = levels_[static_cast<std::size_t>(k)];
  const Patch& tmpl = prev_patches_[static_cast<std::size_t>(k)];
  const double inv_cell = 1.0 / level.cell_m;
  const double inv_sigma2 = 1.0 / (options_.intensity_sigma * options_.intensity_sigma);
  const double prior = 1.0 / (options_.prior_xy_m * options_.prior_xy_m);
  const int total = level.rows * level.cols;
  Eigen::Matrix4d H;
  for (int it = 0; it < options_.iterations; ++it) {
    const Patch cur = Sample(pyramid, mask, Inverse(W), k);
    // Normal equations of J = (gx, gy, -gx y + gy x, 1), weighted: the 10 distinct entries.
    double h[10] = {0}, g4[4] = {0};
    double sum_r2 = 0.0;
    int n = 0;
    for (int r = 1; r + 1 < level.rows; ++r) {
      const float* wa = cur.gray.ptr<float>(r);
      const float* wu = cur.gray.ptr<float>(r - 1);
      const float* wd = cur.gray.ptr<float>(r + 1);
      const float* tp = tmpl.gray.ptr<float>(r);
      const std::uint8_t* va = cur.valid.ptr<std::uint8_t>(r);
      const std::uint8_t* vt = tmpl.valid.ptr<std::uint8_t>(r);
      const double x = options_.near_m + (r + 0.5) * level.cell_m;
      for (int c = 1; c + 1 < level.cols; ++c) {
        if (!va[c] || !vt[c]) continue;
        const double y = options_.half_width_m - (c + 0.5) * level.cell_m;
        const double gx = 0.5 * (wd[c] - wu[c]) * inv_cell;           // d/dx: rows grow with x
        const double gy = -0.5 * (wa[c + 1] - wa[c - 1]) * inv_cell;  // d/dy: cols grow with -y
        const double gt = -gx * y + gy * x;
        const double res = wa[c] + offset - tp[c];
        const double wgt = inv_sigma2 / (1.0 + res * res * inv_sigma2);
        const double wx = wgt * gx, wy = wgt * gy, wt = wgt * gt;
        h[0] += wx * gx, h[1] += wx * gy, h[2] += wx * gt, h[3] += wx;
        h[4] += wy * gy, h[5] += wy * gt, h[6] += wy;
        h[7] += wt * gt, h[8] += wt, h[9] += wgt;
        g4[0] += wx * res, g4[1] += wy * res, g4[2] += wt * res, g4[3] += wgt * res;
        sum_r2 += res * res;
        ++n;
      }
    }
    H << h[0], h[1], h[2], h[3], h[1], h[4], h[5], h[6], h[2], h[5], h[7], h[8], h[3], h[6], h[8],
        h[9];
    Eigen::Vector4d g(g4[0], g4[1], g4[2], g4[3]);
    out.valid_fraction = static_cast<double>(n) / total;
    out.rms = n > 0 ? std::sqrt(sum_r2 / n) : 0.0;
    out.yaw_sigma_rad =
        H(2, 2) > 0 ? 1.0 / std::sqrt(H(2, 2)) : std::numeric_limits<double>::infinity();
    ++out.iterations;
    if (out.valid_fraction < options_.min_valid_fraction) {
      out.reason = "too little floor in view";
      return false;
    }
    // Translation prior on W's translation against odometry's, in D's coordinates.
    const Pose2 e_frame{0, 0, -W.yaw_rad};
    const Point2 e = e_frame * Point2{W.x - W_odometry.x, W.y - W_odometry.y};
    H(0, 0) += prior;
    H(1, 1) += prior;
    g(0) += prior * e.x;
    g(1) += prior * e.y;
    const Eigen::Vector4d delta = H.ldlt().solve(-g);
    if (!delta.allFinite()) {
      out.reason = "the fit did not converge";
      return false;
    }
    W = W * Pose2{delta(0), delta(1), delta(2)};
    offset += delta(3);
    // Converged: on the fine patch when no point moves by more than 0.1 mm (0.06 mrad at the
    // far edge, a third of the measured accuracy); a coarse level only has to bring the fit
    // within reach of the next (a tenth of its cell).
    const double moved = std::hypot(delta(0), delta(1)) + std::abs(delta(2)) * options_.far_m;
    if (moved < (k == 0 ? 1e-4 : 0.1 * level.cell_m)) break;
  }
  return true;
}

void FloorOdometry::Align(const Pyramid& pyramid, const cv::Mat& mask, const Pose2& odometry,
                          FloorMotion& out) const {
  // W = T_cur_prev maps the previous patch's points into the current base frame; each step
  // composes a small rigid D on the right: W <- W * D(a, b, phi). With g the gradient of the
  // warped patch at p: d warped / d(a, b, phi) = g . (1, 0), g . (0, 1), g . (-p_y, p_x).
  Pose2 W = Inverse(odometry);
  const Pose2 W_odometry = W;
  double offset = 0.0;  // brightness: template ~ warped + offset
  for (int k = options_.levels - 1; k >= 0; --k)
    if (!FitLevel(k, pyramid, mask, W_odometry, W, offset, out)) return;
  const Pose2 measured = Inverse(W);
  out.yaw_correction_rad = AngleDifference(measured.yaw_rad, odometry.yaw_rad);
  if (!(out.yaw_sigma_rad <= options_.max_yaw_sigma_rad)) {
    out.reason = "floor texture too weak";
  } else if (out.rms > options_.max_rms) {
    out.reason = "the floor patches disagree";
  } else if (std::abs(out.yaw_correction_rad) > options_.max_yaw_step_rad ||
             Distance(measured.translation(), odometry.translation()) > options_.max_xy_step_m) {
    out.reason = "too far from odometry";
  } else {
    out.accepted = true;
    out.T_prev_cur = measured;
  }
}

}  // namespace floornav::nav
