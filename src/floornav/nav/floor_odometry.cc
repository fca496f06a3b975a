#include "floornav/nav/floor_odometry.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "floornav/core/check.h"
#include "floornav/nav/internal/options_check.h"

namespace floornav::nav {
namespace {

// Bilinear interpolation of a one-channel image (Pixel: its type) at (x, y), 0 <= x <
// cols - 1, 0 <= y < rows - 1. Exact, unlike cv::remap's (which rounds the position to 1/32
// pixel).
template <class Pixel>
float Bilinear(const cv::Mat& image, double x, double y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const Pixel* a = image.ptr<Pixel>(y0) + x0;
  const Pixel* b = image.ptr<Pixel>(y0 + 1) + x0;
  const float a0 = a[0], a1 = a[1], b0 = b[0], b1 = b[1];
  const float top = a0 + fx * (a1 - a0), bottom = b0 + fx * (b1 - b0);
  return top + fy * (bottom - top);
}

// The weighted normal equations of one Gauss-Newton step: the 10 distinct entries of J^T W J
// and J^T W r for J = (gx, gy, -gx y + gy x, 1), the squared residuals, the cells used.
struct NormalSums {
  double h[10] = {0};
  double g[4] = {0};
  double r2 = 0.0;
  double n = 0.0;
};

struct RowView {
  const float* warped;  // the current frame's patch row, and the rows above and below
  const float* up;
  const float* down;
  const float* tmpl;  // the previous frame's
  const std::uint8_t* warped_valid;
  const std::uint8_t* tmpl_valid;
};

// Adds one patch row (cells 1 .. cols - 2) to `sums`: the cells floor in both frames, with
// Cauchy weights. Summed in float along the row, written for the vectoriser (no branch; the
// reduction order is fixed by `omp simd`, so every run gives the same bits), then in double.
void AccumulateRow(const RowView& row, int cols, float x, float y0, float cell, float half_inv_cell,
                   float offset, float inv_sigma2, NormalSums& sums) {
  const float* __restrict wa = row.warped;
  const float* __restrict wu = row.up;
  const float* __restrict wd = row.down;
  const float* __restrict tp = row.tmpl;
  const std::uint8_t* __restrict va = row.warped_valid;
  const std::uint8_t* __restrict vt = row.tmpl_valid;
  float h0 = 0, h1 = 0, h2 = 0, h3 = 0, h4 = 0, h5 = 0, h6 = 0, h7 = 0, h8 = 0, h9 = 0;
  float g0 = 0, g1 = 0, g2 = 0, g3 = 0, r2 = 0, n = 0;
#pragma omp simd reduction(+ : h0, h1, h2, h3, h4, h5, h6, h7, h8, h9, g0, g1, g2, g3, r2, n)
  for (int c = 1; c < cols - 1; ++c) {
    const float m = static_cast<float>(va[c] & vt[c]);  // 0 or 1
    const float y = y0 - static_cast<float>(c) * cell;
    const float gx = (wd[c] - wu[c]) * half_inv_cell;          // d/dx: rows grow with x
    const float gy = (wa[c - 1] - wa[c + 1]) * half_inv_cell;  // d/dy: cols grow with -y
    const float gt = gy * x - gx * y;
    const float res = wa[c] + offset - tp[c];
    const float wgt = m * inv_sigma2 / (1.0f + res * res * inv_sigma2);
    const float wx = wgt * gx, wy = wgt * gy, wt = wgt * gt;
    h0 += wx * gx, h1 += wx * gy, h2 += wx * gt, h3 += wx;
    h4 += wy * gy, h5 += wy * gt, h6 += wy;
    h7 += wt * gt, h8 += wt, h9 += wgt;
    g0 += wx * res, g1 += wy * res, g2 += wt * res, g3 += wgt * res;
    r2 += m * res * res;
    n += m;
  }
  const float hs[10] = {h0, h1, h2, h3, h4, h5, h6, h7, h8, h9}, gs[4] = {g0, g1, g2, g3};
  for (int i = 0; i < 10; ++i) sums.h[i] += hs[i];
  for (int i = 0; i < 4; ++i) sums.g[i] += gs[i];
  sums.r2 += r2;
  sums.n += n;
}

}  // namespace

Expected<void> Validate(const FloorOdometryOptions& o) {
  if (auto ok = detail::RequirePositive("floor_odometry",
                                        {{o.near_m, "near_m"},
                                         {o.cell_m, "cell_m"},
                                         {o.half_width_m, "half_width_m"},
                                         {o.prior_xy_m, "prior_xy_m"},
                                         {o.intensity_sigma, "intensity_sigma"},
                                         {o.max_rms, "max_rms"},
                                         {o.max_yaw_sigma_rad, "max_yaw_sigma_rad"},
                                         {o.max_yaw_step_rad, "max_yaw_step_rad"},
                                         {o.max_yaw_step_still_rad, "max_yaw_step_still_rad"},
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
  if (!(o.max_yaw_step_per_rad >= 0) || !std::isfinite(o.max_yaw_step_per_rad))
    return MakeError(ErrorCode::kConfig, "floor_odometry.max_yaw_step_per_rad must be >= 0");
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
  if (camera_.lens) lens_.emplace(*camera_.lens);
}

Point2 FloorOdometry::CellPoint(const Level& level, int row, int col) const {
  return {options_.near_m + (row + 0.5) * level.cell_m,
          options_.half_width_m - (col + 0.5) * level.cell_m};
}

FloorOdometry::Pyramid FloorOdometry::MakePyramid(const cv::Mat& gray) const {
  // Coarse levels keep the texture only (the image minus its blur): shading and highlights,
  // which move with the camera rather than with the floor, would otherwise dominate what is
  // left of it. Done once per frame here rather than on every sampled patch. The fine level
  // stays in bytes: a quarter of the memory the sampling reads, the same values.
  Pyramid pyramid{gray};
  cv::Mat smooth;  // the previous level, before the texture filter
  if (options_.levels > 1) gray.convertTo(smooth, CV_32F);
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
  Patch patch;
  patch.gray.create(level.rows, level.cols, CV_32F);
  patch.valid.create(level.rows, level.cols, CV_8U);
  const int w = gray.cols, h = gray.rows;
  const bool all_floor = mask.empty();
  const bool bytes = gray.type() == CV_8U;
  // Along a patch row only y changes: the homogeneous pixel moves by a constant step.
  const Eigen::Vector3d step = -level.cell_m * M.col(1);
  for (int r = 0; r < level.rows; ++r) {
    float* out = patch.gray.ptr<float>(r);
    std::uint8_t* ok = patch.valid.ptr<std::uint8_t>(r);
    const Point2 p0 = CellPoint(level, r, 0);
    Eigen::Vector3d q = M * Eigen::Vector3d(p0.x, p0.y, 1.0);
    for (int col = 0; col < level.cols; ++col, q += step) {
      bool inside = false;
      Point2 pixel{-1.0, -1.0}, at{0.0, 0.0};
      if (q.z() > 1e-12) {
        const double inv_z = 1.0 / q.z();
        pixel = {q.x() * inv_z, q.y() * inv_z};
        if (lens_) pixel = (*lens_)(pixel);
        at = {pixel.x * scale + shift, pixel.y * scale + shift};
        inside = at.x >= 1 && at.x <= w - 2 && at.y >= 1 && at.y <= h - 2;
      }
      // Outside the image the patch repeats the nearest edge pixel: its gradient stays
      // small next to the valid cells (which alone enter the fit).
      const double sx = std::clamp(at.x, 0.0, w - 1.001), sy = std::clamp(at.y, 0.0, h - 1.001);
      out[col] = bytes ? Bilinear<std::uint8_t>(gray, sx, sy) : Bilinear<float>(gray, sx, sy);
      ok[col] = inside && (all_floor || mask.ptr<std::uint8_t>(static_cast<int>(
                                            pixel.y + 0.5))[static_cast<int>(pixel.x + 0.5)] > 127);
    }
  }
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
  const float half_inv_cell = static_cast<float>(0.5 * inv_cell);
  const float y0 = static_cast<float>(options_.half_width_m - 0.5 * level.cell_m);
  Eigen::Matrix4d H;
  for (int it = 0; it < options_.iterations; ++it) {
    const Patch cur = Sample(pyramid, mask, Inverse(W), k);
    NormalSums sums;
    for (int r = 1; r + 1 < level.rows; ++r) {
      const RowView row{cur.gray.ptr<float>(r),         cur.gray.ptr<float>(r - 1),
                        cur.gray.ptr<float>(r + 1),     tmpl.gray.ptr<float>(r),
                        cur.valid.ptr<std::uint8_t>(r), tmpl.valid.ptr<std::uint8_t>(r)};
      const double x = options_.near_m + (r + 0.5) * level.cell_m;
      AccumulateRow(row, level.cols, static_cast<float>(x), y0, static_cast<float>(level.cell_m),
                    half_inv_cell, static_cast<float>(offset), static_cast<float>(inv_sigma2),
                    sums);
    }
    const double* h = sums.h;
    H << h[0], h[1], h[2], h[3], h[1], h[4], h[5], h[6], h[2], h[5], h[7], h[8], h[3], h[6], h[8],
        h[9];
    Eigen::Vector4d g(sums.g[0], sums.g[1], sums.g[2], sums.g[3]);
    out.valid_fraction = sums.n / total;
    out.rms = sums.n > 0 ? std::sqrt(sums.r2 / sums.n) : 0.0;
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
    // Converged: on the fine patch when the step moved no point by more than 1 mm. The coarse
    // levels bring the fit within a millimetre, and from there one step lands well inside the
    // fit's accuracy; a finer stop costs a second fine iteration almost every frame for next to
    // nothing (floor_odometry_bench; docs/design-notes-nav.md). A coarse
    // level only has to bring the fit within reach of the next (a tenth of its cell).
    const double moved = std::hypot(delta(0), delta(1)) + std::abs(delta(2)) * options_.far_m;
    if (moved < (k == 0 ? 1e-3 : 0.1 * level.cell_m)) break;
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
  } else if (std::abs(out.yaw_correction_rad) > MaxYawStep(std::abs(odometry.yaw_rad)) ||
             Distance(measured.translation(), odometry.translation()) > options_.max_xy_step_m) {
    out.reason = "too far from odometry";
  } else {
    out.accepted = true;
    out.T_prev_cur = measured;
  }
}

}  // namespace floornav::nav
