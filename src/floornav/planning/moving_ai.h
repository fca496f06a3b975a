// Moving AI grid benchmark files (Sturtevant 2012): `.map` grids and `.scen` query lists.
//
// A `.map` loads as an OccupancyGrid with resolution 1 m and origin (0, 0): `.`, `G` and `S`
// are free, every other character occupied. The file's row y (growing downwards) becomes grid
// row height - 1 - y (row 0 at the bottom, as everywhere in floornav). The benchmark's query
// point (x, y) is the TOP-LEFT corner of file cell (x, y), i.e. the map-frame point
// MovingAiCornerToMap(x, y, height) = (x, height - y).
#pragma once

#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::planning {

Expected<mapping::OccupancyGrid> LoadMovingAiMap(const std::string& path);
// Parses `.map` text; `source` names it in errors.
Expected<mapping::OccupancyGrid> ParseMovingAiMap(const std::string& text,
                                                  const std::string& source);

struct ScenarioQuery {
  int bucket = 0;
  std::string map;  // as written in the file (relative to the benchmark root)
  int map_width = 0;
  int map_height = 0;
  int start_x = 0;  // file convention: corner / cell coordinates, y down
  int start_y = 0;
  int goal_x = 0;
  int goal_y = 0;
  double reference_length = 0.0;  // column 9 (-1 = unreachable)
};

Expected<std::vector<ScenarioQuery>> LoadMovingAiScenarios(const std::string& path);
Expected<std::vector<ScenarioQuery>> ParseMovingAiScenarios(const std::string& text,
                                                            const std::string& source);

inline Point2 MovingAiCornerToMap(double x, double y, int map_height) {
  return {x, static_cast<double>(map_height) - y};
}
inline Point2 MapToMovingAiCorner(Point2 p_map, int map_height) {
  return {p_map.x, static_cast<double>(map_height) - p_map.y};
}

}  // namespace floornav::planning
