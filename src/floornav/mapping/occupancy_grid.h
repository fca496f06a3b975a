// A dense trinary occupancy grid: the interchange format between mapping, planning and
// localization, and what ROS map_server files hold.
//
// Cell (ix, iy) covers [origin.x + ix*res, origin.x + (ix+1)*res) x [origin.y + iy*res, ...):
// iy grows upward (map frame y), so row 0 is the BOTTOM of the map. (A map_server image's first
// row is the top; map_io flips it.)
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "floornav/core/check.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"

namespace floornav::mapping {

enum class CellState : std::uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

struct CellIndex {
  int x = 0;
  int y = 0;
  friend bool operator==(CellIndex a, CellIndex b) = default;
};

struct GridGeometry {
  int width = 0;            // cells along x
  int height = 0;           // cells along y
  double resolution_m = 0;  // cell side
  Point2 origin;            // map-frame position of the lower-left corner of cell (0, 0)

  bool Contains(CellIndex c) const { return c.x >= 0 && c.y >= 0 && c.x < width && c.y < height; }
  // The cell containing p_map (may lie outside the grid: check Contains).
  CellIndex CellAt(Point2 p_map) const;
  std::optional<CellIndex> WorldToCell(Point2 p_map) const;
  Point2 CellCenter(CellIndex c) const;
  double width_m() const { return width * resolution_m; }
  double height_m() const { return height * resolution_m; }
};

Expected<void> Validate(const GridGeometry& geometry);

class OccupancyGrid {
 public:
  OccupancyGrid() = default;
  // Checks width, height >= 0 and resolution > 0 (programmer error otherwise: validate input
  // with Validate(GridGeometry) first).
  explicit OccupancyGrid(GridGeometry geometry, CellState fill = CellState::kUnknown);

  const GridGeometry& geometry() const { return geometry_; }
  int width() const { return geometry_.width; }
  int height() const { return geometry_.height; }
  double resolution_m() const { return geometry_.resolution_m; }

  CellState at(CellIndex c) const {
    FLOORNAV_CHECK(geometry_.Contains(c));
    return cells_[Index(c)];
  }
  CellState at(int x, int y) const { return at(CellIndex{x, y}); }
  void set(CellIndex c, CellState s) {
    FLOORNAV_CHECK(geometry_.Contains(c));
    cells_[Index(c)] = s;
  }
  void set(int x, int y, CellState s) { set(CellIndex{x, y}, s); }
  // Unknown for cells outside the grid.
  CellState StateAt(Point2 p_map) const;
  // True when every cell of the square of cells reaching clearance_m from p's cell (rounded up
  // to whole cells) is inside the grid and free: a spot where a robot of that half-size fits.
  bool IsFreeAround(Point2 p_map, double clearance_m) const;

  // Row-major, row 0 at the bottom.
  const std::vector<CellState>& cells() const { return cells_; }
  std::vector<CellState>& mutable_cells() { return cells_; }

 private:
  std::size_t Index(CellIndex c) const {
    return static_cast<std::size_t>(c.y) * static_cast<std::size_t>(geometry_.width) +
           static_cast<std::size_t>(c.x);
  }
  GridGeometry geometry_;
  std::vector<CellState> cells_;
};

}  // namespace floornav::mapping
