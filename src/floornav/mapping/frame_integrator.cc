#include "floornav/mapping/frame_integrator.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <opencv2/imgproc.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "floornav/core/check.h"

namespace floornav::mapping {

Expected<void> Validate(const FrameIntegratorOptions& o) {
  if (!std::isfinite(o.max_range_m) || !std::isfinite(o.min_range_m) || o.min_range_m < 0 ||
      !(o.max_range_m > o.min_range_m)) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "need 0 <= min_range_m < max_range_m (finite), got {} and {}", o.min_range_m,
                     o.max_range_m);
  }
  if (o.max_range_m > 100) {
    return MakeError(ErrorCode::kInvalidArgument, "max_range_m {} is beyond 100 m", o.max_range_m);
  }
  if (o.min_obstacle_run_px < 1 || o.min_obstacle_run_px > 255) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "min_obstacle_run_px must lie in [1, 255], got {}", o.min_obstacle_run_px);
  }
  return {};
}

namespace {

Expected<void> ValidateCamera(const camera::FloorCamera& camera) {
  if (camera.width_px <= 0 || camera.height_px <= 0 || camera.width_px > 65535 ||
      camera.height_px > 65535) {
    return MakeError(ErrorCode::kInvalidArgument, "camera image size {}x{} is out of range",
                     camera.width_px, camera.height_px);
  }
  if (!camera.H_floor_image.allFinite() || !IsFinite(camera.T_base_floor)) {
    return MakeError(ErrorCode::kInvalidArgument, "camera model is not finite");
  }
  return {};
}

// Convex hull grown outward by `margin` (every vertex replaced by 8 around it).
std::vector<Point2> PaddedHull(const std::vector<cv::Point2f>& points, double margin) {
  if (points.empty()) return {};
  std::vector<cv::Point2f> hull;
  cv::convexHull(points, hull);
  std::vector<cv::Point2f> grown;
  for (const auto& p : hull) {
    for (int k = 0; k < 8; ++k) {
      const double a = k * kPi / 4;
      grown.emplace_back(static_cast<float>(p.x + margin * std::cos(a)),
                         static_cast<float>(p.y + margin * std::sin(a)));
    }
  }
  cv::convexHull(grown, hull);
  std::vector<Point2> out;
  out.reserve(hull.size());
  for (const auto& p : hull) out.push_back({p.x, p.y});
  return out;
}

}  // namespace

FrameIntegrator::FrameIntegrator(const camera::FloorCamera& camera,
                                 const FrameIntegratorOptions& options, double resolution_m)
    : options_(options), resolution_m_(resolution_m) {
  FLOORNAV_CHECK_MSG(Validate(options).has_value(), "invalid FrameIntegratorOptions");
  FLOORNAV_CHECK(resolution_m > 0 && std::isfinite(resolution_m));
  FLOORNAV_CHECK_MSG(ValidateCamera(camera).has_value(), "invalid FloorCamera");
  width_ = camera.width_px;
  height_ = camera.height_px;
  const double min_r = options.min_range_m, max_r = options.max_range_m;

  // 1. Every pixel's floor point (once per calibration), kept only within range.
  std::vector<float> bx(static_cast<std::size_t>(width_) * height_,
                        std::numeric_limits<float>::quiet_NaN());
  std::vector<float> by(bx.size(), std::numeric_limits<float>::quiet_NaN());
  int top = height_;
  double xmin = 1e18, xmax = -1e18, ymin = 1e18, ymax = -1e18;
  for (int v = 0; v < height_; ++v) {
    for (int u = 0; u < width_; ++u) {
      const auto p = camera::PixelToBase(camera, {static_cast<double>(u), static_cast<double>(v)});
      if (!p || !IsFinite(*p)) continue;
      const double r = Norm(*p);
      if (r < min_r || r > max_r) continue;
      const std::size_t i = static_cast<std::size_t>(v) * width_ + u;
      bx[i] = static_cast<float>(p->x);
      by[i] = static_cast<float>(p->y);
      top = std::min(top, v);
      xmin = std::min(xmin, p->x);
      xmax = std::max(xmax, p->x);
      ymin = std::min(ymin, p->y);
      ymax = std::max(ymax, p->y);
    }
  }
  top_row_ = top;
  if (top >= height_) return;  // the camera sees no floor within range: frames vote nothing
  pixel_base_x_.assign(bx.begin() + static_cast<std::ptrdiff_t>(top) * width_, bx.end());
  pixel_base_y_.assign(by.begin() + static_cast<std::ptrdiff_t>(top) * width_, by.end());
  auto base_of = [&](int u, int v) -> std::optional<Point2> {
    if (u < 0 || v < 0 || u >= width_ || v >= height_) return std::nullopt;
    const std::size_t i = static_cast<std::size_t>(v) * width_ + u;
    if (std::isnan(bx[i])) return std::nullopt;
    return Point2{bx[i], by[i]};
  };

  // 2. The base_link lattice (step res/2): which pixel sees each floor point.
  Lattice& L = lattice_;
  L.step = resolution_m / 2;
  L.x0 = xmin - L.step;
  L.y0 = ymin - L.step;
  L.nx = static_cast<int>(std::ceil((xmax - L.x0) / L.step)) + 2;
  L.ny = static_cast<int>(std::ceil((ymax - L.y0) / L.step)) + 2;
  L.pixel.assign(static_cast<std::size_t>(L.nx) * L.ny, kNone);
  std::vector<cv::Point2f> visible;
  for (int j = 0; j < L.ny; ++j) {
    for (int i = 0; i < L.nx; ++i) {
      const Point2 node{L.x0 + i * L.step, L.y0 + j * L.step};
      const double r = Norm(node);
      if (r < min_r || r > max_r) continue;
      const auto px = camera::BaseToPixel(camera, node);
      if (!px || !IsFinite(*px)) continue;
      const int u = static_cast<int>(std::lround(px->x));
      const int v = static_cast<int>(std::lround(px->y));
      const auto seen = base_of(u, v);
      if (!seen) continue;
      // The round trip must land near the node (guards against lens-model folding far outside
      // the image); allow the pixel's own footprint where pixels are coarser than the lattice.
      double footprint = 0;
      for (const auto& [du, dv] :
           {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
        if (const auto n = base_of(u + du, v + dv)) {
          footprint = std::max(footprint, Distance(*n, *seen));
        }
      }
      if (Distance(*seen, node) > resolution_m + footprint) continue;
      L.pixel[static_cast<std::size_t>(j) * L.nx + i] =
          (static_cast<std::uint32_t>(v) << 16) | static_cast<std::uint32_t>(u);
      visible.emplace_back(static_cast<float>(node.x), static_cast<float>(node.y));
    }
  }
  visible_points_ = visible.size();
  hull_base_ = PaddedHull(visible, resolution_m);
}

Expected<FrameIntegrator> FrameIntegrator::Make(const camera::FloorCamera& camera,
                                                const FrameIntegratorOptions& options,
                                                double resolution_m) {
  if (auto ok = Validate(options); !ok) return tl::unexpected(ok.error());
  if (!(resolution_m > 0) || !std::isfinite(resolution_m)) {
    return MakeError(ErrorCode::kInvalidArgument, "resolution must be positive, got {}",
                     resolution_m);
  }
  if (auto ok = ValidateCamera(camera); !ok) return tl::unexpected(ok.error());
  return FrameIntegrator(camera, options, resolution_m);
}

std::vector<int> FrameIntegrator::FindFeet(const cv::Mat& mask) const {
  FLOORNAV_CHECK(mask.type() == CV_8UC1 && mask.cols == width_ && mask.rows == height_);
  const int W = width_;
  // Columns in groups of 16 bytes: a group whose pixels are all floor (or whose columns already
  // have their foot) and that has no non-floor run in progress is skipped with one SIMD test,
  // so the common case (floor) costs one 16-byte load per 16 pixels.
  constexpr int kGroup = 16;
  const int groups = (W + kGroup - 1) / kGroup;
  const int padded = groups * kGroup;
  std::vector<std::uint8_t> run(padded, 0);
  std::vector<std::uint8_t> done(padded, 0);  // 0xff once the column has its foot
  for (int u = W; u < padded; ++u) done[u] = 0xff;
  std::vector<std::uint8_t> active(groups, 0);  // some run in the group is non-zero
  std::vector<int> foot(W, -1);
  int remaining = W;
  const int min_run = options_.min_obstacle_run_px;
  std::vector<std::uint8_t> row_copy(padded, 0xff);
  for (int v = height_ - 1; v >= top_row_ && remaining > 0; --v) {
    const std::uint8_t* src = mask.ptr<std::uint8_t>(v);
    if (padded != W) {  // the last group would read past the row: use a padded copy
      std::memcpy(row_copy.data(), src, static_cast<std::size_t>(W));
      src = row_copy.data();
    }
    for (int g = 0; g < groups; ++g) {
      const int u0 = g * kGroup;
      if (!active[g]) {
#if defined(__SSE2__)
        const __m128i px = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + u0));
        const __m128i dn = _mm_loadu_si128(reinterpret_cast<const __m128i*>(done.data() + u0));
        if (_mm_movemask_epi8(_mm_or_si128(px, dn)) == 0xffff) continue;
#else
        std::uint64_t p0, p1, d0, d1;
        std::memcpy(&p0, src + u0, 8);
        std::memcpy(&p1, src + u0 + 8, 8);
        std::memcpy(&d0, done.data() + u0, 8);
        std::memcpy(&d1, done.data() + u0 + 8, 8);
        constexpr std::uint64_t kHigh = 0x8080808080808080ull;
        if ((((p0 | d0) & kHigh) == kHigh) && (((p1 | d1) & kHigh) == kHigh)) continue;
#endif
      }
      std::uint8_t any = 0;
      for (int u = u0; u < u0 + kGroup && u < W; ++u) {
        if (done[u]) continue;
        if (src[u] >= 128) {
          run[u] = 0;
        } else if (++run[u] >= min_run) {
          // A run from the image's bottom row hides its own base (nearer than the nearest
          // visible floor): the column is blind, nothing in it is seen.
          foot[u] = v + min_run - 1 == height_ - 1 && options_.blind_when_foot_hidden
                        ? height_
                        : v + min_run - 1;
          done[u] = 0xff;
          run[u] = 0;
          --remaining;
        }
        any |= run[u];
      }
      active[g] = any != 0;
    }
  }
  return foot;
}

Expected<IntegrationStats> FrameIntegrator::Integrate(const cv::Mat& mask, const Pose2& T_map_base,
                                                      VoteGrid& grid,
                                                      std::vector<OccupiedVote>* occupied) const {
  if (occupied) occupied->clear();
  if (mask.empty() || mask.type() != CV_8UC1) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "floor mask must be a non-empty 8-bit single-channel image");
  }
  if (mask.cols != width_ || mask.rows != height_) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "floor mask is {}x{} but the camera file is for {}x{} images", mask.cols,
                     mask.rows, width_, height_);
  }
  if (!IsFinite(T_map_base)) {
    return MakeError(ErrorCode::kInvalidArgument, "robot pose is not finite ({})",
                     fmt::format("{} {} {}", T_map_base.x, T_map_base.y, T_map_base.yaw_rad));
  }
  const double res = grid.resolution_m();
  if (std::abs(res - resolution_m_) > 1e-9 * resolution_m_) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "vote grid resolution {} m differs from the integrator's {} m", res,
                     resolution_m_);
  }
  IntegrationStats stats;
  if (top_row_ >= height_ || hull_base_.empty()) return stats;

  const std::vector<int> feet = FindFeet(mask);
  const double c = std::cos(T_map_base.yaw_rad), s = std::sin(T_map_base.yaw_rad);
  const Point2 t = T_map_base.translation();
  const Point2 anchor = grid.anchor();

  // The map-cell window covering the visible hull.
  std::vector<Point2> hull_map(hull_base_.size());
  double wy0 = 1e18, wy1 = -1e18, wx0 = 1e18, wx1 = -1e18;
  for (std::size_t k = 0; k < hull_base_.size(); ++k) {
    const Point2 b = hull_base_[k];
    const Point2 m{t.x + c * b.x - s * b.y, t.y + s * b.x + c * b.y};
    hull_map[k] = {(m.x - anchor.x) / res, (m.y - anchor.y) / res};  // in cell units
    wx0 = std::min(wx0, hull_map[k].x);
    wx1 = std::max(wx1, hull_map[k].x);
    wy0 = std::min(wy0, hull_map[k].y);
    wy1 = std::max(wy1, hull_map[k].y);
  }
  if (std::abs(wx0) > 1e9 || std::abs(wx1) > 1e9 || std::abs(wy0) > 1e9 || std::abs(wy1) > 1e9) {
    return MakeError(ErrorCode::kInvalidArgument, "robot pose is too far from the map anchor");
  }
  const int cx_min = static_cast<int>(std::floor(wx0)), cx_max = static_cast<int>(std::floor(wx1));
  const int cy_min = static_cast<int>(std::floor(wy0)), cy_max = static_cast<int>(std::floor(wy1));
  if (!grid.InRange({cx_min, cy_min}) || !grid.InRange({cx_max, cy_max})) {
    return MakeError(ErrorCode::kOutOfMap,
                     "robot pose ({:.1f}, {:.1f}) is beyond the vote grid's extent", T_map_base.x,
                     T_map_base.y);
  }
  const int win_w = cx_max - cx_min + 1, win_h = cy_max - cy_min + 1;

  // Feet first: occupied cells, deduplicated, marked so the free pass skips them.
  std::vector<CellIndex> foot_cells;
  if (options_.vote_obstacles) {
    foot_cells.reserve(feet.size());
    for (int u = 0; u < width_; ++u) {
      const int v = feet[u];
      if (v < 0 || v >= height_) continue;  // no foot, or a blind column
      const std::size_t i = static_cast<std::size_t>(v - top_row_) * width_ + u;
      const float fx = pixel_base_x_[i], fy = pixel_base_y_[i];
      if (std::isnan(fx)) continue;
      ++stats.columns_with_foot;
      const double mx = t.x + c * fx - s * fy, my = t.y + s * fx + c * fy;
      foot_cells.push_back({static_cast<int>(std::floor((mx - anchor.x) / res)),
                            static_cast<int>(std::floor((my - anchor.y) / res))});
    }
  }
  // Deduplicate through the window bitmap (feet of neighbouring columns share cells).
  thread_local std::vector<std::uint8_t> is_foot;
  is_foot.assign(static_cast<std::size_t>(win_w) * win_h, 0);
  {
    std::size_t kept = 0;
    for (const CellIndex f : foot_cells) {
      const int ix = f.x - cx_min, iy = f.y - cy_min;
      if (ix >= 0 && iy >= 0 && ix < win_w && iy < win_h) {
        std::uint8_t& mark = is_foot[static_cast<std::size_t>(iy) * win_w + ix];
        if (mark) continue;
        mark = 1;
      }
      foot_cells[kept++] = f;
    }
    foot_cells.resize(kept);
  }

  // Free pass: each map cell in the hull, once; its centre back to base_link, to the lattice,
  // to the pixel that sees it.
  const int vote_free = grid.options().vote_free;
  const int max_vote = grid.options().max_vote;
  const int shift = grid.tile_shift();
  const int tmask = grid.tile_size() - 1;
  const Lattice& L = lattice_;
  const double inv_step = 1.0 / L.step;
  const std::size_t n_hull = hull_map.size();
  if (options_.vote_free) {
    for (int cy = cy_min; cy <= cy_max; ++cy) {
      // x-interval of the convex hull on the row's centre line (the hull is padded by a cell).
      const double yc = cy + 0.5;
      double xl = 1e18, xr = -1e18;
      for (std::size_t k = 0; k < n_hull; ++k) {
        const Point2 a = hull_map[k], b = hull_map[(k + 1) % n_hull];
        if (a.y == b.y) {
          if (a.y == yc) {
            xl = std::min({xl, a.x, b.x});
            xr = std::max({xr, a.x, b.x});
          }
        } else if (std::min(a.y, b.y) <= yc && yc <= std::max(a.y, b.y)) {
          const double x = a.x + (yc - a.y) * (b.x - a.x) / (b.y - a.y);
          xl = std::min(xl, x);
          xr = std::max(xr, x);
        }
      }
      if (xl > xr) continue;
      const int x_begin = std::max(cx_min, static_cast<int>(std::floor(xl - 0.5)));
      const int x_end = std::min(cx_max, static_cast<int>(std::floor(xr - 0.5)) + 1);
      // Base-frame lattice coordinates of the first cell centre, then per-cell increments.
      const double mx = anchor.x + (x_begin + 0.5) * res - t.x;
      const double my = anchor.y + (cy + 0.5) * res - t.y;
      double li = (c * mx + s * my - L.x0) * inv_step + 0.5;
      double lj = (-s * mx + c * my - L.y0) * inv_step + 0.5;
      const double di = c * res * inv_step, dj = -s * res * inv_step;
      const std::uint8_t* foot_row = &is_foot[static_cast<std::size_t>(cy - cy_min) * win_w];
      std::int8_t* tile = nullptr;
      int tile_x = std::numeric_limits<int>::min();
      const int row_in_tile = (cy & tmask) << shift;
      for (int cx = x_begin; cx <= x_end; ++cx, li += di, lj += dj) {
        ++stats.cells_examined;
        if (li < 0 || lj < 0) continue;
        const int i = static_cast<int>(li), j = static_cast<int>(lj);
        if (i >= L.nx || j >= L.ny) continue;
        const std::uint32_t e = L.pixel[static_cast<std::size_t>(j) * L.nx + i];
        if (e == kNone) continue;
        const int u = static_cast<int>(e & 0xffffu), v = static_cast<int>(e >> 16);
        if (v <= feet[u]) continue;  // at or beyond the foot: not seen as floor
        if (mask.ptr<std::uint8_t>(v)[u] < 128) continue;  // noise below the foot: no vote
        if (foot_row[cx - cx_min]) continue;
        if ((cx >> shift) != tile_x) {
          tile_x = cx >> shift;
          tile = grid.MutableTileData(tile_x, cy >> shift);
        }
        std::int8_t& vote = tile[row_in_tile | (cx & tmask)];
        vote = static_cast<std::int8_t>(std::min<int>(vote + vote_free, max_vote));
        ++stats.free_cells;
      }
    }
  }
  if (occupied) occupied->reserve(foot_cells.size());
  for (const CellIndex f : foot_cells) {
    if (occupied) occupied->push_back({f, grid.VoteAt(f)});
    grid.VoteOccupied(f);
    ++stats.occupied_cells;
  }
  return stats;
}

}  // namespace floornav::mapping
