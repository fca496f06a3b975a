// The paper's planner (§4): obstacles grown by half the robot width, a visibility graph on the
// convex corners of the grown obstacles, and A* with the Euclidean heuristic. Paths are the
// exact Euclidean shortest polylines among the C-space obstacles.
//
// C-space. The map is resampled into square C-space cells (`cspace_subcells` per map cell side).
// A C-space cell is blocked when any point of it lies closer than
// robot_width_m / 2 + safety_margin_m to an obstacle cell (the exact square-to-square distance,
// from a Euclidean distance transform), so every point of a free cell is at least that far from
// every obstacle: the growth is the round (disk) growth, not a square dilation, which is the
// paper's "enlarged and smoothed" obstacles: curved corridors stay passable and a door a few cm
// wider than the robot stays open. Unknown cells are free or obstacles (`unknown`). The
// smoothing pass (`smoothing_m`) then fills one-cell-wide dead-end notches of free space, which
// a robot cannot use and which only add graph corners; it never opens a blocked cell and never
// closes a through passage.
//
// Polygons. The C-space obstacles are the exact union of blocked C-space cell squares (a
// simplification that never cuts into them: no simplification at all beyond merging collinear
// edges). Graph nodes are their convex corners: lattice points with exactly one blocked cell
// among the four around them. Two nodes are linked when they see each other and the link is
// tangent at both ends (the only links a shortest path can use). Links are computed lazily, per
// node, the first time A* expands it, and cached; UpdateMap drops only the cached links whose
// visibility region meets the changed area (PlannerOptions::precompute_graph builds all at once).
//
// Visibility follows the GPPC any-angle rules: a segment may not cross the interior of a blocked
// cell, run along an edge shared by two blocked cells, or squeeze through a corner between two
// diagonally blocked cells. Outside the map counts as blocked.
//
// Exact mode (benchmarks): no growth, no smoothing, one C-space cell per map cell, so the
// obstacles are exactly the union of the blocked map cells and lengths are comparable with
// optimal any-angle planners (Anya, Polyanya) on the Moving AI maps (see moving_ai.h for the
// corner convention).
//
// Thread safety: Plan() and IsPathFree() are const and may be called from several threads
// (the lazy link cache is guarded); SetMap/UpdateMap need exclusive access.
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::planning {

struct PlannerOptions {
  // In floornav's configuration derived from the robot model (robot.footprint plus
  // robot.planning_clearance_m, app/config.h), not a key of its own.
  double robot_width_m = 0.45;
  // Extra clearance on each side. A door of width w passes when
  // w >= robot_width_m + 2 * safety_margin_m (plus up to one C-space cell when it is not
  // aligned with the grid); the paper grows by half the width only, so the default is 0.
  double safety_margin_m = 0.0;
  // Fills free dead-end notches one C-space cell wide, up to this depth (0 = off).
  double smoothing_m = 0.05;
  std::string unknown = "free";  // "free" (exploration) or "obstacle"
  // With unknown = "free": a metre through unknown cells costs this many metres (>= 1), so a
  // route over known floor wins over a shorter guess through space nobody has seen unless the
  // guess saves enough. Links are still the visibility graph's straight segments; 1 = plain
  // Euclidean shortest paths.
  double unknown_cost = 1.0;
  bool exact = false;  // no growth, no smoothing, C-space = the map's blocked cells
  std::string goal_in_obstacle = "reject";  // "reject" (kGoalBlocked) or "nearest" reachable
  // A start inside the grown zone escapes to the nearest free point within this distance;
  // farther than that it is kStartBlocked.
  double max_escape_m = 0.5;
  // C-space cells per map cell side (1..4; ignored when exact). 2 keeps a door exactly
  // robot_width_m + 5 cm wide open on a 5 cm map (its free strip is 5 cm: two half cells).
  int cspace_subcells = 2;
  bool precompute_graph = false;  // build every link in SetMap instead of lazily
  // ALT landmarks for static maps (benchmarks): SetMap builds the whole graph and the graph
  // distances from this many landmark corners, which sharpen the A* heuristic in mazes.
  // Costs 4 bytes per lattice point per landmark; UpdateMap drops them (back to Euclidean).
  int landmarks = 0;
};

template <class V>
void VisitFields(PlannerOptions& o, V& v) {
  v("robot_width_m", o.robot_width_m);
  v("safety_margin_m", o.safety_margin_m);
  v("smoothing_m", o.smoothing_m);
  v("unknown", o.unknown);
  v("unknown_cost", o.unknown_cost);
  v("exact", o.exact);
  v("goal_in_obstacle", o.goal_in_obstacle);
  v("max_escape_m", o.max_escape_m);
  v("cspace_subcells", o.cspace_subcells);
  v("precompute_graph", o.precompute_graph);
  v("landmarks", o.landmarks);
}

Expected<void> Validate(const PlannerOptions& options);

// A polyline in the map frame (metres). A single waypoint and length 0 when start == goal.
struct Path {
  std::vector<Point2> waypoints;
  double length_m = 0.0;
};

double Length(const std::vector<Point2>& waypoints);

struct PlanStats {
  std::int64_t graph_nodes = 0;     // convex corners of the C-space obstacles
  std::int64_t graph_links = 0;     // links computed so far (directed, cached)
  std::int64_t expanded_nodes = 0;  // A* expansions in this query
  std::int64_t nodes_scanned = 0;   // lazy link computations done by this query
};

struct PlanResult {
  Path path;                   // from start_used to goal_used
  bool start_escaped = false;  // the start was in the grown zone: the path starts at start_used
  Point2 start_used;
  bool goal_moved = false;  // goal_in_obstacle == "nearest" moved the goal to goal_used
  Point2 goal_used;
  PlanStats stats;
};

// The C-space grid: `blocked` is CV_8UC1 (1 = blocked, 0 = free), height x width of `geometry`,
// row 0 = the BOTTOM of the map (flip it vertically to show it as an image).
struct CSpaceGrid {
  mapping::GridGeometry geometry;
  cv::Mat blocked;
  bool IsBlocked(Point2 p_map) const;  // true outside the grid
};

class VisibilityPlanner {
 public:
  explicit VisibilityPlanner(PlannerOptions options = {});
  ~VisibilityPlanner();
  VisibilityPlanner(VisibilityPlanner&&) noexcept;
  VisibilityPlanner& operator=(VisibilityPlanner&&) noexcept;

  const PlannerOptions& options() const;

  // Builds the C-space, the graph corners and (with precompute_graph) the links.
  // kInvalidArgument for invalid options or an empty grid.
  Expected<void> SetMap(const mapping::OccupancyGrid& grid);
  // Same result as SetMap(grid); when the geometry is unchanged only the region around the
  // changed cells is recomputed and only the links that could see it are dropped. A changed
  // geometry (the map grew) is a full rebuild.
  Expected<void> UpdateMap(const mapping::OccupancyGrid& grid);
  bool HasMap() const;

  // Shortest path from start_map to goal_map (map frame, metres). Errors: kInvalidArgument
  // (NaN/inf, or no map), kOutOfMap, kStartBlocked (no free point within max_escape_m),
  // kGoalBlocked (goal in the grown zone with "reject", or no reachable point with "nearest"),
  // kNoPath (start and goal in different free regions). Never searches endlessly: the search is
  // bounded by the graph, and disconnected regions are rejected up front.
  Expected<PlanResult> Plan(Point2 start_map, Point2 goal_map) const;

  // Every segment of `path` is collision-free in the current C-space (the replanning trigger).
  bool IsPathFree(const Path& path) const;
  // Whether the straight segment is collision-free in the current C-space.
  bool IsSegmentFree(Point2 a_map, Point2 b_map) const;

  const CSpaceGrid& CSpace() const;
  // Convex corners (map frame) and the links computed so far, for drawing.
  std::vector<Point2> GraphNodes() const;
  std::vector<std::pair<Point2, Point2>> GraphLinks() const;
  PlanStats Stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace floornav::planning
