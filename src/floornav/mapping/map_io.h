// ROS map_server maps: a YAML file naming an image (PGM, PNG, ...), its resolution and origin.
//
// Loading follows map_server's rules: p = (255 - value) / 255 (or value / 255 with negate),
// occupied when p > occupied_thresh, free when p < free_thresh, unknown otherwise ("trinary"
// and "scale"); "raw" takes the values as 0..100 occupancy with 255 unknown. The image's first
// row is the top of the map; `origin` is the pose of the lower-left pixel. A non-zero origin
// yaw is refused (kUnsupported), never ignored.
// Saving writes trinary PGM (0 occupied, 254 free, 205 unknown) and its YAML, both atomically.
#pragma once

#include <string>

#include "floornav/core/error.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::mapping {

struct RosMapMetadata {
  std::string image;  // as written in the YAML (relative to the YAML's folder)
  double resolution_m = 0.05;
  Pose2 origin;
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
  std::string mode = "trinary";
};

Expected<OccupancyGrid> LoadRosMap(const std::string& yaml_path);
// Also returns the metadata, for tools that need to write the map back the same way.
Expected<OccupancyGrid> LoadRosMap(const std::string& yaml_path, RosMapMetadata* metadata);
// Writes yaml_path and an image beside it named after the YAML's stem (map.yaml -> map.pgm).
Expected<void> SaveRosMap(const OccupancyGrid& grid, const std::string& yaml_path);

}  // namespace floornav::mapping
