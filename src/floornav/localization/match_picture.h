// Pictures of a match, for people: the global map in grey, its wall segments in blue, and the
// local map's occupied cells and segments drawn in red where the match puts them.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "floornav/core/geometry.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::localization {

struct PictureOptions {
  // Crop of the global map to draw (map frame); empty (zero size) = the whole map.
  Point2 min_corner;
  Point2 max_corner;
  double pixels_per_m = 20.0;
};

// BGR image. `local` may be null (only the global map and its segments and angles).
cv::Mat DrawMatch(const mapping::OccupancyGrid& global, const std::vector<Segment>& global_segments,
                  const std::vector<Angle>& global_angles, const mapping::OccupancyGrid* local,
                  const Pose2& T_global_local, const LocalizerOptions& options,
                  const PictureOptions& picture);

}  // namespace floornav::localization
