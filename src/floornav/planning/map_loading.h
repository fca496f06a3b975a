// Loads any map the planner accepts, by file extension: ROS map_server / floornav YAML
// (`.yaml`, `.yml`) or a Moving AI grid (`.map`, resolution 1, see moving_ai.h).
#pragma once

#include <string>

#include "floornav/core/error.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::planning {

enum class MapFormat { kRosYaml, kMovingAi };

struct LoadedMap {
  mapping::OccupancyGrid grid;
  MapFormat format = MapFormat::kRosYaml;
};

Expected<LoadedMap> LoadPlanningMap(const std::string& path);

}  // namespace floornav::planning
