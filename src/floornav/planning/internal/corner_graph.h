// The planner's graph: the C-space of a map, the lattice of its cell corners (the convex
// corners of the C-space obstacles are the graph's nodes), the links between corners that see
// each other tangentially (computed lazily per quadrant sector and cached), the connected
// components of the free cells, and where query points attach. The search over this graph is
// in corner_search.h (as OMPL separates validity checking and planners).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/planning/internal/cspace.h"
#include "floornav/planning/internal/flat_index.h"
#include "floornav/planning/internal/lattice.h"
#include "floornav/planning/planner.h"

namespace floornav::planning::internal {

// The cached links of one corner. A corner's links lie in its two tangent quadrants
// Q0 = (bx, -by) and Q1 = (-bx, by) ((bx, by) points to its blocked cell). A taut path that
// arrives in direction d1 leaves between d1 and the quadrant's axis towards the blocked cell
// (A0 = (bx, 0), A1 = (0, by)), so links are swept per quadrant only as far from that axis as a
// search needed: covered[q] is the angle measure m (|dy|/|dx| in Q0, |dx|/|dy| in Q1, 0 on the
// axis) up to which quadrant q has been swept (den 0 = infinity = the whole quadrant).
struct Links {
  std::int32_t corner = -1;  // lattice id of the corner (-1: a free slot)
  std::vector<std::int32_t> to;
  std::vector<std::int32_t> dx, dy;  // to - corner, in lattice cells
  std::vector<double> cost;
  ScanBox box;
  bool started[2] = {false, false};
  std::int64_t cov_num[2] = {0, 0};
  std::int64_t cov_den[2] = {1, 1};
};

// Where a query point attaches to the lattice.
struct Anchor {
  Point2 point;               // lattice coordinates of the (possibly moved) query point
  std::int32_t lattice = -1;  // the corner it connects through
  Point2 corner;
  std::vector<std::int32_t> cells;  // free cells (row-major index) containing the point
  // At a pinch corner (two diagonal cells blocked) the point belongs to one free cell only:
  // links must leave into that cell's closed quadrant (qx, qy).
  unsigned mask = kAllDirections;
  int qx = 0, qy = 0;
  bool Allows(Point2 d) const { return (qx == 0 || d.x * qx >= 0) && (qy == 0 || d.y * qy >= 0); }
};

inline constexpr double kLatticeEps = 1e-9;

// Lattice coordinates: corner (x, y) of C-space cells, id y * (W + 1) + x. The link cache and
// the labels are filled lazily by const queries (callers serialise them).
struct CornerGraph {
  CSpaceParams params;
  mapping::OccupancyGrid raw;
  CSpaceGrid cs;
  double cell_m = 1.0;
  double unknown_extra = 0.0;  // unknown_cost - 1 when unknown cells are free, else 0
  int W = 0, H = 0;            // C-space cells
  std::vector<std::uint8_t> codes;
  std::int64_t node_count = 0;

  mutable FlatIndex slot_of;  // corner lattice id -> slots index (-1: dropped)
  mutable std::vector<Links> slots;
  mutable std::vector<std::int32_t> free_slots;
  mutable std::int64_t link_count = 0;
  LatticeIndex index;  // blocked runs per row, corner candidates per lattice row
  // 4-connected components of free cells, per free run ("gap" between blocked runs): row cy
  // has Runs(cy).size() + 1 gaps (some empty), the first at gap_off[cy].
  mutable std::vector<std::int32_t> gap_off;
  mutable std::vector<std::int32_t> gap_label;
  mutable bool labels_dirty = true;
  mutable std::int64_t scans_this_query = 0;

  // The C-space of `grid` (grown and smoothed per `options`), its corners, no links yet.
  void Build(const mapping::OccupancyGrid& grid, const PlannerOptions& options);
  // `grid` has the geometry of the current map: recomputes the C-space where its cells
  // changed and drops the links that looked there. False when no cell changed.
  bool Update(const mapping::OccupancyGrid& grid);

  CellView View() const { return CellView(cs.blocked.data, W, H, cs.blocked.step[0]); }
  std::size_t Stride() const { return static_cast<std::size_t>(W) + 1; }
  std::int32_t LatticeId(int x, int y) const {
    return static_cast<std::int32_t>(static_cast<std::size_t>(y) * Stride() +
                                     static_cast<std::size_t>(x));
  }
  Point2 LatticePoint(std::int32_t id) const {
    return {static_cast<double>(id % static_cast<std::int32_t>(Stride())),
            static_cast<double>(id / static_cast<std::int32_t>(Stride()))};
  }
  // Map frame to lattice coordinates; values within 1e-7 cells of a grid line snap onto it, so
  // waypoints that went through the map frame land back on their corners.
  Point2 ToLattice(Point2 p_map) const;
  Point2 ToMap(Point2 p_lattice) const { return cs.geometry.origin + p_lattice * cell_m; }
  bool Inside(Point2 p_lattice) const {
    return p_lattice.x >= 0 && p_lattice.y >= 0 && p_lattice.x <= W && p_lattice.y <= H;
  }

  // Cost of the segment a-b (lattice coordinates): its length, plus (unknown_cost - 1) times
  // the part of it over unknown map cells (sampled every half map cell).
  double Cost(Point2 a, Point2 b) const;
  double Cost(Point2 a, long dx, long dy) const {
    return Cost(a, a + Point2{static_cast<double>(dx), static_cast<double>(dy)});
  }
  bool CellBlocked(int cx, int cy) const { return View().Blocked(cx, cy); }

  // After the C-space cells of rows [cy0, cy1] changed: the index and the corner codes there.
  void RefreshRows(int cy0, int cy1);
  void SetCodes(int ly0, int ly1);

  // ---- The link cache ----
  void DropSlot(std::int32_t lattice) const;
  void ClearLinks() const;
  Links& SlotFor(std::int32_t u) const;
  // Links of corner u in tangent quadrant q with angle measure from the axis up to num/den
  // (see Links), computing the part not swept yet.
  const Links& EnsureSector(std::int32_t u, int q, std::int64_t num, std::int64_t den) const;
  // Every link of corner u (both tangent quadrants whole).
  const Links& LinksOf(std::int32_t u) const {
    EnsureSector(u, 0, 1, 0);
    return EnsureSector(u, 1, 1, 0);
  }

  // ---- Free-space components and query points ----
  void ComputeLabels() const;
  // The component label of free cell (cx, cy).
  std::int32_t LabelAt(int cx, int cy) const;
  // Free cells whose closed square contains p (lattice coordinates).
  std::vector<std::int32_t> FreeCellsAt(Point2 p) const;
  // The anchor of p (lattice coordinates), none when p is in no free cell.
  std::optional<Anchor> MakeAnchor(Point2 p) const;
  // Nearest point of a free cell to p (lattice coordinates) within max_cells, if any; when
  // `allowed_labels` is given, only cells with one of those labels.
  std::optional<Point2> NearestFreePoint(Point2 p, double max_cells,
                                         const std::vector<std::int32_t>* allowed) const;
  std::vector<std::int32_t> LabelsOf(const Anchor& a) const;
};

}  // namespace floornav::planning::internal
