#include "floornav/mapping/internal/lut_integrator_peer.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace floornav::mapping::internal {

LutIntegratorPeer::LutIntegratorPeer(const camera::FloorCamera& camera,
                                     const FrameIntegratorOptions& options, double resolution_m)
    : options_(options),
      resolution_m_(resolution_m),
      width_(camera.width_px),
      height_(camera.height_px) {
  const std::size_t n = static_cast<std::size_t>(width_) * height_;
  top_row_ = height_;
  base_x_.assign(n, std::numeric_limits<float>::quiet_NaN());
  base_y_.assign(n, std::numeric_limits<float>::quiet_NaN());
  for (int v = 0; v < height_; ++v) {
    for (int u = 0; u < width_; ++u) {
      const auto p = camera::PixelToBase(camera, {static_cast<double>(u), static_cast<double>(v)});
      if (!p || !IsFinite(*p)) continue;
      const double r = Norm(*p);
      if (r < options.min_range_m || r > options.max_range_m) continue;
      base_x_[static_cast<std::size_t>(v) * width_ + u] = static_cast<float>(p->x);
      base_y_[static_cast<std::size_t>(v) * width_ + u] = static_cast<float>(p->y);
      top_row_ = std::min(top_row_, v);
    }
  }
}

int LutIntegratorPeer::FootOf(const cv::Mat& mask, int u) const {
  const int min_run = options_.min_obstacle_run_px;
  int run = 0;
  for (int v = height_ - 1; v >= 0; --v) {
    if (mask.at<std::uint8_t>(v, u) >= 128) {
      run = 0;
    } else if (++run >= min_run) {
      const int foot = v + min_run - 1;
      return foot == height_ - 1 && options_.blind_when_foot_hidden ? height_ : foot;
    }
  }
  return -1;
}

void LutIntegratorPeer::Integrate(const cv::Mat& mask, const Pose2& T_map_base,
                                  VoteGrid& grid) const {
  const double res = resolution_m_;
  const double c = std::cos(T_map_base.yaw_rad), s = std::sin(T_map_base.yaw_rad);
  const Point2 t = T_map_base.translation(), anchor = grid.anchor();
  auto cell_of = [&](std::size_t i) {
    const float fx = base_x_[i], fy = base_y_[i];
    const double mx = t.x + c * fx - s * fy, my = t.y + s * fx + c * fy;
    return CellIndex{static_cast<int>(std::floor((mx - anchor.x) / res)),
                     static_cast<int>(std::floor((my - anchor.y) / res))};
  };
  // Cells within max_range_m of the robot: a square bitmap, 1 = seen free, 2 = a foot.
  const int reach = static_cast<int>(std::ceil(options_.max_range_m / res)) + 2;
  const CellIndex centre{static_cast<int>(std::floor((t.x - anchor.x) / res)),
                         static_cast<int>(std::floor((t.y - anchor.y) / res))};
  const int side = 2 * reach + 1;
  std::vector<std::uint8_t> marks(static_cast<std::size_t>(side) * side, 0);
  auto mark = [&](CellIndex cell) -> std::uint8_t& {
    return marks[static_cast<std::size_t>(cell.y - centre.y + reach) * side +
                 (cell.x - centre.x + reach)];
  };
  // Each column's foot, then the floor pixels below the feet row by row (the table's order).
  std::vector<int> foot(width_);
  std::vector<CellIndex> feet;
  for (int u = 0; u < width_; ++u) {
    foot[u] = FootOf(mask, u);
    if (foot[u] < 0 || foot[u] >= height_ || !options_.vote_obstacles) continue;
    const std::size_t i = static_cast<std::size_t>(foot[u]) * width_ + u;
    if (std::isnan(base_x_[i])) continue;
    const CellIndex cell = cell_of(i);
    if (mark(cell) != 2) feet.push_back(cell);
    mark(cell) = 2;
  }
  if (options_.vote_free) {
    for (int v = height_ - 1; v >= top_row_; --v) {
      const std::uint8_t* m = mask.ptr<std::uint8_t>(v);
      const std::size_t row = static_cast<std::size_t>(v) * width_;
      for (int u = 0; u < width_; ++u) {
        if (v <= foot[u] || m[u] < 128 || std::isnan(base_x_[row + u])) continue;
        std::uint8_t& cell_mark = mark(cell_of(row + u));
        if (cell_mark == 0) cell_mark = 1;
      }
    }
  }
  for (int y = 0; y < side; ++y) {
    for (int x = 0; x < side; ++x) {
      if (marks[static_cast<std::size_t>(y) * side + x] == 1)
        grid.VoteFree({centre.x - reach + x, centre.y - reach + y});
    }
  }
  for (const CellIndex f : feet) grid.VoteOccupied(f);
}

}  // namespace floornav::mapping::internal
