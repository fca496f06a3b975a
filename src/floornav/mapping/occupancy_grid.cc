#include "floornav/mapping/occupancy_grid.h"

#include <cmath>

namespace floornav::mapping {

CellIndex GridGeometry::CellAt(Point2 p_map) const {
  return {static_cast<int>(std::floor((p_map.x - origin.x) / resolution_m)),
          static_cast<int>(std::floor((p_map.y - origin.y) / resolution_m))};
}

std::optional<CellIndex> GridGeometry::WorldToCell(Point2 p_map) const {
  if (!IsFinite(p_map)) return std::nullopt;
  const double fx = (p_map.x - origin.x) / resolution_m;
  const double fy = (p_map.y - origin.y) / resolution_m;
  if (fx < 0 || fy < 0 || fx >= width || fy >= height) return std::nullopt;
  return CellIndex{static_cast<int>(fx), static_cast<int>(fy)};
}

Point2 GridGeometry::CellCenter(CellIndex c) const {
  return {origin.x + (c.x + 0.5) * resolution_m, origin.y + (c.y + 0.5) * resolution_m};
}

Expected<void> Validate(const GridGeometry& g) {
  if (!(g.resolution_m > 0) || !std::isfinite(g.resolution_m)) {
    return MakeError(ErrorCode::kInvalidArgument, "resolution must be a positive number, got {}",
                     g.resolution_m);
  }
  if (g.width < 0 || g.height < 0) {
    return MakeError(ErrorCode::kInvalidArgument, "grid size must not be negative, got {}x{}",
                     g.width, g.height);
  }
  if (!IsFinite(g.origin)) {
    return MakeError(ErrorCode::kInvalidArgument, "grid origin is not finite");
  }
  return {};
}

OccupancyGrid::OccupancyGrid(GridGeometry geometry, CellState fill) : geometry_(geometry) {
  FLOORNAV_CHECK(geometry_.width >= 0 && geometry_.height >= 0);
  FLOORNAV_CHECK(geometry_.resolution_m > 0);
  cells_.assign(static_cast<std::size_t>(geometry_.width) * geometry_.height, fill);
}

CellState OccupancyGrid::StateAt(Point2 p_map) const {
  const auto c = geometry_.WorldToCell(p_map);
  return c ? at(*c) : CellState::kUnknown;
}

bool OccupancyGrid::IsFreeAround(Point2 p_map, double clearance_m) const {
  const int r = static_cast<int>(std::ceil(clearance_m / geometry_.resolution_m));
  const CellIndex c = geometry_.CellAt(p_map);
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const CellIndex n{c.x + dx, c.y + dy};
      if (!geometry_.Contains(n) || at(n) != CellState::kFree) return false;
    }
  }
  return true;
}

}  // namespace floornav::mapping
