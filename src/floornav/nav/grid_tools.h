// Occupancy-grid helpers of the navigator: the planning grid (reference map + live map + sonar
// obstacles) and exploration frontiers.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::nav {

// A grid at `resolution_m` covering the union of the reference map (optional), the live map and
// the `include` points padded by `pad_m` (so a goal in unseen space lies inside the grid).
// Cells take the reference's state, overridden by every cell the live map knows; then every
// `occupied` point marks its cell occupied. Resolution <= 0 means the live map's. With
// chunk_m > 0 the bounds are rounded outward to multiples of chunk_m, so the geometry (and the
// planner's incremental update) stays the same while the map grows inside a chunk.
mapping::OccupancyGrid ComposePlanningGrid(const mapping::OccupancyGrid* reference,
                                           const mapping::OccupancyGrid& live,
                                           const std::vector<Point2>& occupied,
                                           const std::vector<Point2>& include, double pad_m,
                                           double resolution_m = 0.0, double chunk_m = 0.0);

struct Frontier {
  Point2 target;              // a frontier cell centre near the cluster's centroid (map frame)
  Point2 centroid;            // mean of the cluster's cells
  int size_cells = 0;         // number of frontier cells in the cluster
  std::vector<Point2> cells;  // centres of the cluster's cells
};

// Frontier cells: free cells with an unknown 4-neighbour (cells on the grid edge count as next to
// unknown). Clusters are 8-connected; clusters smaller than `min_size_cells` are dropped.
std::vector<Frontier> FindFrontiers(const mapping::OccupancyGrid& grid, int min_size_cells);

// When no route is free: the obstacle cells to forget so that `start` and `goal` connect, those
// of the weakest barrier between them. A cell's block is the strongest obstacle evidence within
// `radius_m` (the planner's growth, plus the 1.5 cells its square-to-square distance adds); a
// path costs, per cell, its length times 1 + 1000 x block, so the cheapest crosses the least
// evidence, and is the shortest such path. The cells returned
// are the obstacles within that reach of the path's blocked cells, except those within
// radius_m + keep_start_m of `start` (the robot sees what stands next to it).
// `evidence`: row-major, geometry.width x geometry.height (row 0 = the bottom); 0 no obstacle,
// 1..254 an obstacle's evidence (its vote strength), 255 an obstacle never to forget.
// Empty when start or goal lies outside the grid or only unforgettable obstacles separate them.
std::vector<mapping::CellIndex> WeakestBarrier(const mapping::GridGeometry& geometry,
                                               const std::vector<std::uint8_t>& evidence,
                                               Point2 start, Point2 goal, double radius_m,
                                               double keep_start_m = 0.1);

// Fraction of the `truth` grid's free cells that `map` also calls free, and of the cells `map`
// knows, the fraction whose state agrees with `truth` (sampled at `map`'s cell centres).
struct MapAccuracy {
  double free_coverage = 0.0;   // of truth-free cells, known free in map
  double agreement = 0.0;       // of cells map knows (free or occupied), same class in truth
  double free_precision = 0.0;  // of cells map calls free, free in truth
  long known_cells = 0;
};
MapAccuracy CompareMaps(const mapping::OccupancyGrid& map, const mapping::OccupancyGrid& truth);

}  // namespace floornav::nav
