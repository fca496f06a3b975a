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
  // Row cy (0 <= cy < height), width() bytes, non-zero = blocked.
  const std::uint8_t* Row(int cy) const { return data_ + static_cast<std::size_t>(cy) * step_; }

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
// Run-length index of a CellView, so that sweeps skip free space instead of visiting it cell by
// cell: the blocked runs of every cell row, and per lattice row the points where a corner or a
// diagonal pinch can be (the only lattice points a sweep has to look at; they all lie where a
// row changes between blocked and free).
struct Run {
  std::int32_t s = 0, e = 0;  // blocked cells [s, e) of one row
};
struct LatticePt {
  std::int32_t x = 0;
  std::uint8_t code = 0;  // CornerCode
};
class LatticeIndex {
 public:
  void Build(const CellView& view);
  // After cells of rows [y0, y1] changed: recomputes their runs and lattice rows [y0, y1 + 1].
  void UpdateRows(const CellView& view, int y0, int y1);
  const std::vector<Run>& Runs(int cy) const { return runs_[static_cast<std::size_t>(cy)]; }
  const std::vector<LatticePt>& Points(int ly) const {
    return points_[static_cast<std::size_t>(ly)];
  }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  void RowRuns(const CellView& view, int cy);
  void RowPoints(const CellView& view, int ly);
  int width_ = 0, height_ = 0;
  std::vector<std::vector<Run>> runs_;          // height rows
  std::vector<std::vector<LatticePt>> points_;  // height + 1 lattice rows
};

// `index` must describe `view`. Cost: the rows of the visible region times the blocked runs and
// corners they meet (free space is skipped).
void ScanVisible(const CellView& view, const LatticeIndex& index,
                 const std::vector<std::uint8_t>& codes, int ox, int oy, unsigned quadrant_mask,
                 const std::function<void(int, int)>& on_node, ScanBox* bbox);
// A bound on the local slope |dx| / |dy| of the directions in quadrant (qx, qy); den == 0 is
// +infinity (the local x axis, direction (qx, 0)); num == 0 is the local y axis (0, qy).
struct SlopeBound {
  std::int64_t num = 0;
  std::int64_t den = 1;
  bool open = false;
};
// Like ScanVisible for the directions of quadrant (qx, qy) whose local slope lies between lo and
// hi (lo <= hi; a closed bound at 0 or infinity includes that axis ray). Reports the visible
// lattice points with a non-zero code in that sector.
void ScanSector(const CellView& view, const LatticeIndex& index,
                const std::vector<std::uint8_t>& codes, int ox, int oy, int qx, int qy,
                SlopeBound lo, SlopeBound hi, const std::function<void(int, int)>& on_node,
                ScanBox* bbox);
// The same, building the index on the fly (tests, one-off scans).
void ScanVisible(const CellView& view, const std::vector<std::uint8_t>& codes, int ox, int oy,
                 unsigned quadrant_mask, const std::function<void(int, int)>& on_node,
                 ScanBox* bbox);
inline constexpr unsigned kAllDirections = 0xFF;

// Whether segment a-b (lattice coordinates, any real values) is visible. Exact for lattice
// endpoints.
bool SegmentVisible(const CellView& view, Point2 a, Point2 b);

}  // namespace floornav::planning::internal
