// Visibility among blocked grid cells, on the lattice of cell corners (GPPC any-angle rules).
//
// Cell (cx, cy) is the unit square [cx, cx+1] x [cy, cy+1]; lattice point (X, Y) is a corner.
// Outside the grid every cell is blocked. A segment is visible when it crosses no blocked cell
// interior, runs along no edge shared by two blocked cells and passes through no lattice point
// whose two cells on either side of it (the anti-diagonal pair) are both blocked.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "floornav/core/geometry.h"

namespace floornav::planning::internal {

class CellView {
 public:
  CellView() = default;
  CellView(const std::uint8_t* data, int width, int height, std::size_t step)
      : data_(data), width_(width), height_(height), step_(step) {}
  bool Blocked(int cx, int cy) const {
    if (cx < 0 || cy < 0 || cx >= width_ || cy >= height_) return true;
    return data_[static_cast<std::size_t>(cy) * step_ + static_cast<std::size_t>(cx)] != 0;
  }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  const std::uint8_t* data_ = nullptr;
  int width_ = 0;
  int height_ = 0;
  std::size_t step_ = 0;
};

// The corner code of lattice point (X, Y): 0 unless exactly one of its four cells is blocked;
// then 1 + (bx > 0) + 2 * (by > 0) where (bx, by) in {-1, 1}^2 points to the blocked cell.
std::uint8_t CornerCode(const CellView& view, int x, int y);
inline int CornerBx(std::uint8_t code) { return ((code - 1) & 1) ? 1 : -1; }
inline int CornerBy(std::uint8_t code) { return ((code - 1) & 2) ? 1 : -1; }
// Whether the line through corner `code` with direction (dx, dy) stays tangent to its blocked
// cell (does not enter it on either side).
inline bool Tangent(std::uint8_t code, long dx, long dy) {
  return (dx * CornerBx(code)) * (dy * CornerBy(code)) <= 0;
}

// Every lattice point with a non-zero code in `codes` ((width+1) x (height+1), row-major)
// visible from lattice point (ox, oy), reported once each as on_node(X, Y). `quadrant_mask` bit
// q selects the open quadrant with signs (q & 1 ? -1 : +1, q & 2 ? -1 : +1); bit 4 + a the
// axis ray a (0 +x, 1 -x, 2 +y, 3 -y). Grows `bbox` (x0, y0, x1, y1 in cells) by every cell the
// sweep looked at. Cost: the visible area.
struct ScanBox {
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -(1 << 30), y1 = -(1 << 30);
  void Add(int x, int y) {
    if (x < x0) x0 = x;
    if (y < y0) y0 = y;
    if (x > x1) x1 = x;
    if (y > y1) y1 = y;
  }
};
void ScanVisible(const CellView& view, const std::vector<std::uint8_t>& codes, int ox, int oy,
                 unsigned quadrant_mask, const std::function<void(int, int)>& on_node,
                 ScanBox* bbox);
inline constexpr unsigned kAllDirections = 0xFF;

// Whether segment a-b (lattice coordinates, any real values) is visible. Exact for lattice
// endpoints.
bool SegmentVisible(const CellView& view, Point2 a, Point2 b);

}  // namespace floornav::planning::internal
