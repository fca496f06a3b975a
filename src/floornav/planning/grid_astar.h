// The baseline the visibility-graph planner is measured against: A* on the 8-connected grid of
// cell centres (octile moves, no corner cutting: a diagonal move needs both side cells free),
// with the octile heuristic. This is what grid planners such as NavFn / Smac 2D approximate.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::planning {

struct GridPath {
  std::vector<mapping::CellIndex> cells;
  double length_cells = 0.0;  // octile length between cell centres, in cells
  std::int64_t expanded = 0;
};

// `blocked`: CV_8UC1, non-zero = blocked, row y = cell row y. kStartBlocked / kGoalBlocked /
// kOutOfMap / kNoPath as for the visibility planner.
Expected<GridPath> GridAStar(const cv::Mat& blocked, mapping::CellIndex start,
                             mapping::CellIndex goal);

// Reusable scratch for many queries on one grid (benchmarks).
class GridAStarSolver {
 public:
  explicit GridAStarSolver(cv::Mat blocked);
  Expected<GridPath> Solve(mapping::CellIndex start, mapping::CellIndex goal);

 private:
  cv::Mat blocked_;
  std::vector<double> g_;
  std::vector<std::uint32_t> stamp_;
  std::vector<std::int32_t> parent_;
  std::vector<std::uint8_t> closed_;
  std::uint32_t generation_ = 0;
};

}  // namespace floornav::planning
