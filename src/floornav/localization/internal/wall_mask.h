// Private to localization: which cells are wall (see LocalizerOptions::wall_reach_m).
#pragma once

#include <cstdint>
#include <vector>

#include "floornav/mapping/occupancy_grid.h"

namespace floornav::localization::internal {

// 1 for cells that are not free and lie within `reach` cells (Chebyshev) of an occupied cell.
std::vector<std::uint8_t> WallMask(const mapping::OccupancyGrid& grid, int reach);
int WallReachCells(double wall_reach_m, double resolution_m);

// Chamfer (3-4) distance of every cell to the nearest set cell of `mask`, in thirds of a
// cell, capped at 255.
std::vector<std::uint8_t> ChamferDistance(const std::vector<std::uint8_t>& mask, int width,
                                          int height);

}  // namespace floornav::localization::internal
