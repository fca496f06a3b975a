#include "floornav/planning/internal/cspace.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace floornav::planning::internal {

int CSpaceInfluence(const CSpaceParams& params) {
  if (params.exact) return 0;
  return static_cast<int>(std::ceil(params.grow_cells)) + 2 + params.smoothing_passes + 1;
}

void ComputeCSpaceReference(const mapping::OccupancyGrid& raw, const CSpaceParams& params,
                            cv::Rect rect, cv::Mat& blocked) {
  const int k = params.exact ? 1 : params.subcells;
  const cv::Rect full(0, 0, raw.width() * k, raw.height() * k);
  rect &= full;
  if (rect.empty()) return;
  const int pad = CSpaceInfluence(params);
  cv::Rect window(rect.x - pad, rect.y - pad, rect.width + 2 * pad, rect.height + 2 * pad);
  window &= full;

  cv::Mat obstacle(window.height, window.width, CV_8UC1);
  const auto& cells = raw.cells();
  const int raw_w = raw.width();
  for (int y = 0; y < window.height; ++y) {
    auto* row = obstacle.ptr<std::uint8_t>(y);
    const int ry = (window.y + y) / k;
    const auto* raw_row = cells.data() + static_cast<std::size_t>(ry) * raw_w;
    for (int x = 0; x < window.width; ++x) {
      const mapping::CellState s = raw_row[(window.x + x) / k];
      row[x] = (s == mapping::CellState::kOccupied ||
                (params.unknown_blocked && s == mapping::CellState::kUnknown))
                   ? 1
                   : 0;
    }
  }
  cv::Mat pre;
  if (params.exact || params.grow_cells <= 0.0) {
    pre = obstacle;
  } else {
    // Square-to-square distance between C-space cells = centre distance to the obstacle set
    // dilated by one cell in x and y (per axis, max(0, |d| - 1)).
    cv::Mat dilated;
    cv::dilate(obstacle, dilated, cv::Mat::ones(3, 3, CV_8UC1), cv::Point(-1, -1), 1,
               cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::Mat free_mask = dilated == 0;  // 255 where free
    cv::Mat dist;
    cv::distanceTransform(free_mask, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
    const float threshold = static_cast<float>(params.grow_cells - 1e-4);
    pre = cv::Mat(window.height, window.width, CV_8UC1);
    for (int y = 0; y < window.height; ++y) {
      const float* d = dist.ptr<float>(y);
      auto* out = pre.ptr<std::uint8_t>(y);
      for (int x = 0; x < window.width; ++x) out[x] = d[x] < threshold ? 1 : 0;
    }
  }
  if (!params.exact && params.smoothing_passes > 0) {
    // Fill free cells with three or four blocked 4-neighbours (dead-end notches one cell wide).
    // Jacobi passes so the result is local: pass n only reads pass n-1. Outside the grid does
    // not count as blocked here.
    cv::Mat next = pre.clone();
    for (int pass = 0; pass < params.smoothing_passes; ++pass) {
      bool changed = false;
      for (int y = 0; y < window.height; ++y) {
        const auto* row = pre.ptr<std::uint8_t>(y);
        const auto* up = y + 1 < window.height ? pre.ptr<std::uint8_t>(y + 1) : nullptr;
        const auto* dn = y > 0 ? pre.ptr<std::uint8_t>(y - 1) : nullptr;
        auto* out = next.ptr<std::uint8_t>(y);
        for (int x = 0; x < window.width; ++x) {
          if (row[x]) continue;
          const int n = (x > 0 && row[x - 1]) + (x + 1 < window.width && row[x + 1]) +
                        (up && up[x]) + (dn && dn[x]);
          if (n >= 3) {
            out[x] = 1;
            changed = true;
          }
        }
      }
      if (!changed) break;
      next.copyTo(pre);
    }
  }
  const cv::Rect inner(rect.x - window.x, rect.y - window.y, rect.width, rect.height);
  pre(inner).copyTo(blocked(rect));
}

namespace {

bool IsObstacle(mapping::CellState s, bool unknown_blocked) {
  return s == mapping::CellState::kOccupied ||
         (unknown_blocked && s == mapping::CellState::kUnknown);
}

// Jacobi notch-filling passes on `pre` (h rows of w cells, row stride `step`, 0/1): a free
// cell with three or four blocked 4-neighbours becomes blocked; outside the window does not
// count as blocked. In place, keeping the previous pass's rows y - 1 and y. Stops early when a
// pass changes nothing.
void Smooth(std::uint8_t* pre, std::size_t step, int w, int h, int passes) {
  if (passes <= 0 || w <= 0 || h <= 0) return;
  // Zero-bordered row copies, so the inner loop has no bounds tests (and vectorises).
  std::vector<std::uint8_t> below(static_cast<std::size_t>(w) + 2, 0),
      here(static_cast<std::size_t>(w) + 2, 0), above(static_cast<std::size_t>(w) + 2, 0);
  for (int pass = 0; pass < passes; ++pass) {
    std::uint8_t changed = 0;
    std::fill(below.begin(), below.end(), 0);
    std::copy_n(pre, w, here.data() + 1);
    for (int y = 0; y < h; ++y) {
      if (y + 1 < h) {
        std::copy_n(pre + static_cast<std::size_t>(y + 1) * step, w, above.data() + 1);
      } else {
        std::fill(above.begin(), above.end(), 0);
      }
      const std::uint8_t* row = here.data() + 1;
      const std::uint8_t* up = above.data() + 1;
      const std::uint8_t* dn = below.data() + 1;
      std::uint8_t* out = pre + static_cast<std::size_t>(y) * step;
      for (int x = 0; x < w; ++x) {
        const std::uint8_t n = row[x - 1] + row[x + 1] + up[x] + dn[x];
        const std::uint8_t v = row[x] | (n >= 3 ? 1 : 0);
        changed |= v ^ row[x];
        out[x] = v;
      }
      below.swap(here);
      here.swap(above);
    }
    if (!changed) break;
  }
}

// C-space distances of columns [x0, x0 + n) (relative to raw cell 0 of dl/dr) from the raw
// distances to the nearest obstacle cell on the left (dl) and right (dr): column x = c * K + o
// is max(0, min(dl * K - (K - 1 - o), dr * K - o)) cells from the nearest obstacle column,
// capped at 255.
template <int K>
void ExpandDistances(const int* dl, const int* dr, int x0, int n, std::uint8_t* out) {
  int x = 0;
  auto one = [&](int c, int o) {
    const int d = std::max(0, std::min(dl[c] * K - (K - 1 - o), dr[c] * K - o));
    out[x++] = static_cast<std::uint8_t>(std::min(d, 255));
  };
  int c = x0 / K, o = x0 % K;
  for (; o != 0 && x < n; o = (o + 1) % K) {
    one(c, o);
    if (o == K - 1) ++c;
  }
  for (; x + K <= n; ++c) {
    for (int oo = 0; oo < K; ++oo) one(c, oo);
  }
  for (int oo = 0; x < n; ++oo) one(c, oo);
}

// Per raw row within reach of `window` (rows [*ry_lo, *ry_hi]): the horizontal distance
// (C-space cells, capped at 255) from each window column to the row's nearest obstacle cell
// (dist_out, row-major, window.width per row) and whether the row has any (any_out).
void RowObstacleDistances(const mapping::OccupancyGrid& raw, bool unknown_blocked, int k, int W,
                          const cv::Rect& window, int max_reach, int max_gap,
                          std::vector<std::uint8_t>* dist_out, std::vector<std::uint8_t>* any_out,
                          int* ry_lo, int* ry_hi) {
  const auto& cells = raw.cells();
  const int raw_w = raw.width();
  const int ww = window.width, wh = window.height;
  // Horizontal distance (C-space cells, capped at 255) from each window column to the
  // nearest obstacle cell of each raw row within reach.
  const int x_lo = std::max(0, window.x - max_reach), x_hi = std::min(W, window.x + ww + max_reach);
  *ry_lo = std::max(0, (window.y - max_gap - 1) / k);
  *ry_hi = std::min(raw.height() - 1, (window.y + wh + max_gap) / k);
  const int lo = *ry_lo, hi = *ry_hi;
  const int rows = hi - lo + 1;
  dist_out->assign(static_cast<std::size_t>(rows) * ww, 255);
  any_out->assign(static_cast<std::size_t>(rows), 0);
  std::vector<std::uint8_t>& dist = *dist_out;
  std::vector<std::uint8_t>& any = *any_out;
  // Per raw row: distances in raw cells to the nearest obstacle cell on the left (dl) and
  // on the right (dr), then per C-space column x (raw cell c = x / k, offset o = x % k): 0 in an
  // obstacle cell, else min(dl * k - (k - 1 - o), dr * k - o).
  const int c_lo = x_lo / k, c_hi = (x_hi - 1) / k;
  const int raw_span = c_hi - c_lo + 1;
  std::vector<std::uint8_t> obstacle(static_cast<std::size_t>(raw_span));
  std::vector<int> dl(static_cast<std::size_t>(raw_span)), dr(static_cast<std::size_t>(raw_span));
  constexpr int kFar = 1 << 20;
  for (int ry = lo; ry <= hi; ++ry) {
    const auto* raw_row = cells.data() + static_cast<std::size_t>(ry) * raw_w + c_lo;
    std::uint8_t has = 0;
    for (int c = 0; c < raw_span; ++c) {
      const std::uint8_t o = IsObstacle(raw_row[c], unknown_blocked) ? 1 : 0;
      obstacle[static_cast<std::size_t>(c)] = o;
      has |= o;
    }
    if (!has) continue;
    any[static_cast<std::size_t>(ry - lo)] = 1;
    int last = -kFar;
    for (int c = 0; c < raw_span; ++c) {
      if (obstacle[static_cast<std::size_t>(c)]) last = c;
      dl[static_cast<std::size_t>(c)] = c - last;
    }
    last = kFar;
    for (int c = raw_span - 1; c >= 0; --c) {
      if (obstacle[static_cast<std::size_t>(c)]) last = c;
      dr[static_cast<std::size_t>(c)] = last - c;
    }
    std::uint8_t* out = dist.data() + static_cast<std::size_t>(ry - lo) * ww;
    switch (k) {
      case 1:
        ExpandDistances<1>(dl.data(), dr.data(), window.x - c_lo, ww, out);
        break;
      case 2:
        ExpandDistances<2>(dl.data(), dr.data(), window.x - 2 * c_lo, ww, out);
        break;
      case 3:
        ExpandDistances<3>(dl.data(), dr.data(), window.x - 3 * c_lo, ww, out);
        break;
      default:
        ExpandDistances<4>(dl.data(), dr.data(), window.x - 4 * c_lo, ww, out);
        break;
    }
  }
}

// The grown flags of `window` (C-space cells) into pre: blocked when an obstacle cell of the
// raw map is nearer than grow_cells (square to square). False when the growth reaches 255
// cells or more (the caller falls back to the reference).
bool GrowObstacles(const mapping::OccupancyGrid& raw, const CSpaceParams& params, int k, int W,
                   const cv::Rect& window, std::uint8_t* pre_data, std::size_t pre_step) {
  const bool unknown_blocked = params.unknown_blocked;
  const int ww = window.width, wh = window.height;
  // A cell is blocked when some obstacle cell is at square-to-square distance < r, i.e. with
  // per-axis gaps gx = max(0, |dx| - 1), gy = max(0, |dy| - 1): gx^2 + gy^2 < r^2 (r shaved
  // by 1e-4 as in the reference). For each gap gy, reach[gy] is the largest |dx| allowed.
  const double r = params.grow_cells - 1e-4;
  const double r2 = r * r;
  const int max_gap = static_cast<int>(std::ceil(r));  // gy < r
  std::vector<int> reach(static_cast<std::size_t>(max_gap) + 1, 0);
  for (int g = 0; g <= max_gap; ++g) {
    int h = 0;
    while (static_cast<double>(h) * h + static_cast<double>(g) * g < r2) ++h;
    reach[static_cast<std::size_t>(g)] = h;  // gx < h  <=>  |dx| <= h
  }
  const int max_reach = reach[0];
  if (max_reach >= 255) return false;
  std::vector<std::uint8_t> dist, any;
  int ry_lo = 0, ry_hi = -1;
  RowObstacleDistances(raw, unknown_blocked, k, W, window, max_reach, max_gap, &dist, &any, &ry_lo,
                       &ry_hi);
  for (int y = 0; y < wh; ++y) {
    const int cy = window.y + y;
    std::uint8_t* out = pre_data + static_cast<std::size_t>(y) * pre_step;
    const int a = std::max(ry_lo, (cy - max_gap - 1) / k);
    const int b = std::min(ry_hi, (cy + max_gap + 1) / k);
    for (int ry = a; ry <= b; ++ry) {
      if (!any[static_cast<std::size_t>(ry - ry_lo)]) continue;
      // Gap between row cy and the C-space rows [ry * k, ry * k + k - 1] of raw row ry.
      const int dy = std::max({0, ry * k - cy, cy - (ry * k + k - 1)});
      const int gy = std::max(0, dy - 1);
      if (gy > max_gap || reach[static_cast<std::size_t>(gy)] == 0) continue;
      const std::uint8_t thr = static_cast<std::uint8_t>(reach[static_cast<std::size_t>(gy)]);
      const std::uint8_t* d = dist.data() + static_cast<std::size_t>(ry - ry_lo) * ww;
      for (int x = 0; x < ww; ++x) out[x] |= d[x] <= thr ? 1 : 0;
    }
  }
  return true;
}

}  // namespace

void ComputeCSpace(const mapping::OccupancyGrid& raw, const CSpaceParams& params, cv::Rect rect,
                   cv::Mat& blocked) {
  const int k = params.exact ? 1 : params.subcells;
  const int W = raw.width() * k, H = raw.height() * k;
  const cv::Rect full(0, 0, W, H);
  rect &= full;
  if (rect.empty()) return;
  const int passes = params.exact ? 0 : params.smoothing_passes;
  // The smoothing passes reach `passes` cells: compute the grown flags on a window that much
  // (plus one) larger. The growth itself is computed exactly for every window cell.
  cv::Rect window(rect.x - passes - 1, rect.y - passes - 1, rect.width + 2 * passes + 2,
                  rect.height + 2 * passes + 2);
  window &= full;
  const int ww = window.width, wh = window.height;
  // The grown flags of the window: straight into `blocked` when the window is the rect (a full
  // build), else in a temporary.
  const bool direct = window == rect;
  std::vector<std::uint8_t> temp;
  std::uint8_t* pre_data;
  std::size_t pre_step;
  if (direct) {
    pre_data = blocked.ptr<std::uint8_t>(window.y) + window.x;
    pre_step = blocked.step[0];
    for (int y = 0; y < wh; ++y) std::fill_n(pre_data + y * pre_step, ww, 0);
  } else {
    temp.assign(static_cast<std::size_t>(ww) * wh, 0);
    pre_data = temp.data();
    pre_step = static_cast<std::size_t>(ww);
  }
  const auto& cells = raw.cells();
  const int raw_w = raw.width();
  const bool unknown_blocked = params.unknown_blocked;
  const bool grow = !params.exact && params.grow_cells > 0.0;
  if (!grow) {
    for (int y = 0; y < wh; ++y) {
      const auto* raw_row = cells.data() + static_cast<std::size_t>((window.y + y) / k) * raw_w;
      std::uint8_t* out = pre_data + static_cast<std::size_t>(y) * pre_step;
      for (int x = 0; x < ww; ++x) {
        out[x] = IsObstacle(raw_row[(window.x + x) / k], unknown_blocked) ? 1 : 0;
      }
    }
  } else if (!GrowObstacles(raw, params, k, W, window, pre_data, pre_step)) {
    return ComputeCSpaceReference(raw, params, rect, blocked);
  }
  Smooth(pre_data, pre_step, ww, wh, passes);
  if (direct) return;
  for (int y = 0; y < rect.height; ++y) {
    const std::uint8_t* src =
        pre_data + static_cast<std::size_t>(rect.y - window.y + y) * pre_step + (rect.x - window.x);
    std::copy_n(src, rect.width, blocked.ptr<std::uint8_t>(rect.y + y) + rect.x);
  }
}

}  // namespace floornav::planning::internal
