// The paper's §4 vote grid: square cells holding a small integer vote, raised when a cell is seen
// free and lowered when it is seen occupied, clamped, and classified by two thresholds into free /
// obstacle / unknown. Clamping is what lets a free corridor survive a passing person and a moved
// box fade: a cell never holds more evidence than max_vote (or min_vote).
//
// Memory: cells live in square tiles allocated only where a vote has landed; everything else is
// unknown and costs nothing but a null pointer in the tile directory. The grid grows in every
// direction; growing reallocates only the directory of tile pointers, never a tile.
//
// Cell indexing: cell (x, y) covers [anchor.x + x*res, anchor.x + (x+1)*res) x
// [anchor.y + y*res, ...) in the map frame; x and y may be negative. The anchor is fixed at
// construction (default the map origin), so indices never shift as the grid grows.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::mapping {

struct VoteGridOptions {
  double resolution_m = 0.05;   // cell side (the paper: 5 cm)
  int tile_size_cells = 32;     // tile side; a power of two in [8, 256]
  int vote_free = 1;            // added when a cell is seen free (once per frame at most)
  int vote_occupied = 2;        // subtracted when a cell is seen occupied
  int min_vote = -8;            // clamp; >= -127
  int max_vote = 8;             // clamp; <= 127
  int free_threshold = 2;       // vote >= free_threshold: free
  int occupied_threshold = -2;  // vote <= occupied_threshold: obstacle; else unknown
};

template <class V>
void VisitFields(VoteGridOptions& o, V& v) {
  v("resolution_m", o.resolution_m);
  v("tile_size_cells", o.tile_size_cells);
  v("vote_free", o.vote_free);
  v("vote_occupied", o.vote_occupied);
  v("min_vote", o.min_vote);
  v("max_vote", o.max_vote);
  v("free_threshold", o.free_threshold);
  v("occupied_threshold", o.occupied_threshold);
}

// kInvalidArgument naming the field: resolution not positive/finite, tile size not a power of
// two in range, votes not positive, clamps outside [-127, 127], thresholds not
// min_vote <= occupied_threshold < 0 < free_threshold <= max_vote.
Expected<void> Validate(const VoteGridOptions& options);

// Inclusive-exclusive range of cell indices: [min_x, max_x) x [min_y, max_y). Empty when
// max <= min.
struct CellBounds {
  int min_x = 0;
  int min_y = 0;
  int max_x = 0;
  int max_y = 0;
  bool empty() const { return max_x <= min_x || max_y <= min_y; }
  int width() const { return empty() ? 0 : max_x - min_x; }
  int height() const { return empty() ? 0 : max_y - min_y; }
  bool Contains(CellIndex c) const {
    return c.x >= min_x && c.x < max_x && c.y >= min_y && c.y < max_y;
  }
  friend bool operator==(const CellBounds&, const CellBounds&) = default;
};

struct VoteGridStats {
  std::size_t tiles = 0;
  std::size_t free_cells = 0;
  std::size_t occupied_cells = 0;
  std::size_t unknown_voted_cells = 0;  // voted but between the thresholds
  std::size_t bytes_allocated = 0;
  // Bytes per square metre of mapped (free or obstacle) area; 0 when nothing is mapped.
  double bytes_per_mapped_m2 = 0;
};

class VoteGrid {
 public:
  // Checks Validate(options) (a programmer error otherwise: validate user options first).
  explicit VoteGrid(const VoteGridOptions& options = {}, Point2 anchor = {0, 0});
  VoteGrid(VoteGrid&&) noexcept = default;
  VoteGrid& operator=(VoteGrid&&) noexcept = default;
  VoteGrid(const VoteGrid& other);
  VoteGrid& operator=(const VoteGrid& other);

  const VoteGridOptions& options() const { return options_; }
  double resolution_m() const { return options_.resolution_m; }
  Point2 anchor() const { return anchor_; }

  // The cell containing p_map (any finite point; no allocation).
  CellIndex CellAt(Point2 p_map) const;
  Point2 CellCenter(CellIndex c) const;

  // Tiles exist only within kMaxTileIndex tiles of the anchor on each side (with 32-cell
  // tiles of 5 cm: +-1.6 km), which bounds the tile directory; votes outside are dropped.
  static constexpr int kMaxTileIndex = 1024;
  bool InRange(CellIndex c) const {
    const int tx = c.x >> tile_shift_, ty = c.y >> tile_shift_;
    return tx >= -kMaxTileIndex && tx < kMaxTileIndex && ty >= -kMaxTileIndex && ty < kMaxTileIndex;
  }

  // Adds delta to the cell's vote, clamped to [min_vote, max_vote]; allocates its tile.
  // Ignored outside InRange.
  void AddVote(CellIndex c, int delta);
  // Ignores non-finite points.
  void AddVote(Point2 p_map, int delta);
  // Convenience: +vote_free / -vote_occupied.
  void VoteFree(CellIndex c) { AddVote(c, options_.vote_free); }
  void VoteOccupied(CellIndex c) { AddVote(c, -options_.vote_occupied); }
  // Overwrites a vote (clamped); for loading and seeding from a map. Ignored outside InRange.
  void SetVote(CellIndex c, int vote);

  // 0 for never-voted cells.
  int VoteAt(CellIndex c) const;
  CellState StateAt(CellIndex c) const { return Classify(VoteAt(c)); }
  // kUnknown for non-finite points.
  CellState StateAt(Point2 p_map) const;
  CellState Classify(int vote) const {
    if (vote >= options_.free_threshold) return CellState::kFree;
    if (vote <= options_.occupied_threshold) return CellState::kOccupied;
    return CellState::kUnknown;
  }
  bool IsAllocated(CellIndex c) const;

  // The union of allocated tiles (tile-aligned), empty when nothing was voted.
  CellBounds AllocatedBounds() const;
  // The tight bounds of cells that are free or obstacle (not unknown); empty when none.
  CellBounds KnownBounds() const;
  // Dense snapshot over AllocatedBounds() (planning, localization and the web use this).
  // Geometry: origin = CellCenter(min) - res/2, so OccupancyGrid cell (i, j) is vote cell
  // (min_x + i, min_y + j).
  OccupancyGrid ToOccupancyGrid() const;
  // Dense snapshot over any bounds (cells outside allocated tiles are unknown).
  OccupancyGrid ToOccupancyGrid(const CellBounds& bounds) const;
  // Votes over a dense window, row-major from min_y (0 for unallocated cells).
  std::vector<std::int8_t> VotesIn(const CellBounds& bounds) const;

  std::size_t BytesAllocated() const;
  std::size_t TileCount() const { return tile_count_; }
  VoteGridStats Stats() const;

  // Seeds a grid from a map: free cells get max_vote, obstacles min_vote, unknown 0. The grid's
  // anchor is the map's origin, so cells line up exactly. Fails (kInvalidArgument) when the
  // map's resolution differs from options.resolution_m by more than 1e-9 relative.
  static Expected<VoteGrid> FromOccupancyGrid(const OccupancyGrid& map,
                                              const VoteGridOptions& options);

  // Low-level tile access for integrators and file I/O. Tiles are tile_size x tile_size int8
  // votes, row-major, row 0 at the tile's bottom. Tile (tx, ty) holds cells
  // [tx*T, (tx+1)*T) x [ty*T, (ty+1)*T).
  int tile_size() const { return options_.tile_size_cells; }
  int tile_shift() const { return tile_shift_; }
  // nullptr when not allocated.
  const std::int8_t* TileData(int tx, int ty) const;
  // Allocates (zeroed) when needed; a programmer error beyond kMaxTileIndex.
  std::int8_t* MutableTileData(int tx, int ty);
  // Allocated tile coordinates, in directory order (ty, then tx ascending).
  std::vector<CellIndex> AllocatedTiles() const;

 private:
  std::int8_t* FindTile(int tx, int ty) const;
  void GrowDirectory(int tx, int ty);

  VoteGridOptions options_;
  Point2 anchor_;
  int tile_shift_ = 5;
  int tile_mask_ = 31;
  // Directory of tile pointers over tiles [dir_x0, dir_x0 + dir_w) x [dir_y0, dir_y0 + dir_h).
  int dir_x0_ = 0;
  int dir_y0_ = 0;
  int dir_w_ = 0;
  int dir_h_ = 0;
  std::vector<std::unique_ptr<std::int8_t[]>> tiles_;
  std::size_t tile_count_ = 0;
};

}  // namespace floornav::mapping
