// Test-only: scores a built map against ground-truth occupancy (the world rasterised at the
// same resolution) with a tolerance in cells.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "floornav/mapping/occupancy_grid.h"
#include "floornav/mapping/vote_grid.h"

namespace floornav::mapping::testing {

struct MapScore {
  std::size_t map_occupied = 0;
  std::size_t map_free = 0;
  double occupied_precision = 0;  // map obstacles within tolerance of a true obstacle
  double seen_wall_recall = 0;    // seen true obstacle cells with a map obstacle nearby
  std::size_t seen_walls = 0;
  double free_inside_obstacles = 0;  // map free cells deep inside true obstacles (fraction)
  double free_on_obstacles = 0;      // map free cells on any true obstacle cell (fraction)
};

inline bool NearState(const OccupancyGrid& g, CellIndex c, int tol, CellState s) {
  for (int dy = -tol; dy <= tol; ++dy) {
    for (int dx = -tol; dx <= tol; ++dx) {
      const CellIndex n{c.x + dx, c.y + dy};
      if (g.geometry().Contains(n) && g.at(n) == s) return true;
    }
  }
  return false;
}

// `seen` marks truth cells (same geometry as truth) the camera saw as an obstacle foot.
inline MapScore ScoreMap(const VoteGrid& map, const OccupancyGrid& truth,
                         const std::vector<std::uint8_t>& seen, int tol = 1) {
  MapScore s;
  const auto& g = truth.geometry();
  std::size_t occ_ok = 0, deep = 0, on = 0;
  // Our map, sampled on the truth's lattice (same resolution, aligned origins).
  OccupancyGrid ours(g);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) ours.set(x, y, map.StateAt(g.CellCenter({x, y})));
  }
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const CellState m = ours.at(x, y);
      if (m == CellState::kOccupied) {
        ++s.map_occupied;
        occ_ok += NearState(truth, {x, y}, tol, CellState::kOccupied);
      } else if (m == CellState::kFree) {
        ++s.map_free;
        if (truth.at(x, y) == CellState::kOccupied) {
          ++on;
          bool all = true;
          for (int dy = -1; dy <= 1 && all; ++dy) {
            for (int dx = -1; dx <= 1 && all; ++dx) {
              const CellIndex n{x + dx, y + dy};
              all = g.Contains(n) && truth.at(n) == CellState::kOccupied;
            }
          }
          deep += all;
        }
      }
    }
  }
  std::size_t seen_ok = 0;
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      if (!seen[static_cast<std::size_t>(y) * g.width + x]) continue;
      ++s.seen_walls;
      seen_ok += NearState(ours, {x, y}, tol, CellState::kOccupied);
    }
  }
  s.occupied_precision = s.map_occupied ? double(occ_ok) / s.map_occupied : 0;
  s.seen_wall_recall = s.seen_walls ? double(seen_ok) / s.seen_walls : 0;
  s.free_inside_obstacles = s.map_free ? double(deep) / s.map_free : 0;
  s.free_on_obstacles = s.map_free ? double(on) / s.map_free : 0;
  return s;
}

}  // namespace floornav::mapping::testing
