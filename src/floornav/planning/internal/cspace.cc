#include "floornav/planning/internal/cspace.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace floornav::planning::internal {

int CSpaceInfluence(const CSpaceParams& params) {
  if (params.exact) return 0;
  return static_cast<int>(std::ceil(params.grow_cells)) + 2 + params.smoothing_passes + 1;
}

void ComputeCSpace(const mapping::OccupancyGrid& raw, const CSpaceParams& params, cv::Rect rect,
                   cv::Mat& blocked) {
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

}  // namespace floornav::planning::internal
