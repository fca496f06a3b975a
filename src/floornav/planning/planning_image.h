// A picture of a plan: the map (free white, obstacles black, unknown grey), the grown zone of
// the C-space (pink), the graph corners (blue dots) and computed links (light blue), and the
// path (green) from start (green dot) to goal (red dot). Pure drawing, no I/O.
#pragma once

#include <opencv2/core.hpp>

#include "floornav/mapping/occupancy_grid.h"
#include "floornav/planning/planner.h"

namespace floornav::planning {

struct PlanningImageOptions {
  int min_side_px = 480;   // small maps are scaled up to at least this
  int max_side_px = 2400;  // large ones down to at most this
  bool draw_links = true;
  std::size_t max_links = 20000;  // more than this are not drawn (unreadable anyway)
};

// BGR8 image, north up (map row 0 at the bottom of the picture).
cv::Mat DrawPlanningImage(const VisibilityPlanner& planner, const mapping::OccupancyGrid& map,
                          const PlanResult* result, const PlanningImageOptions& options = {});

}  // namespace floornav::planning
