// C-space construction from an occupancy grid (see planner.h for the rules).
#pragma once

#include <opencv2/core.hpp>

#include "floornav/mapping/occupancy_grid.h"

namespace floornav::planning::internal {

struct CSpaceParams {
  int subcells = 1;          // C-space cells per map cell side
  double grow_cells = 0.0;   // growth radius in C-space cells (0 with exact)
  int smoothing_passes = 0;  // notch-filling passes
  bool unknown_blocked = false;
  bool exact = false;
};

// Writes the blocked flags (1 blocked, 0 free) of the C-space cells in `rect` into `blocked`
// (CV_8UC1, the whole C-space, row 0 = bottom), reading only the raw cells that can influence
// them. ComputeCSpace over the whole grid and over any set of rects covering a change agree.
void ComputeCSpace(const mapping::OccupancyGrid& raw, const CSpaceParams& params, cv::Rect rect,
                   cv::Mat& blocked);

// The same result through OpenCV (dilation, cv::distanceTransform, per-cell smoothing): the
// straightforward version, kept as the reference in tests and the benchmark peer.
void ComputeCSpaceReference(const mapping::OccupancyGrid& raw, const CSpaceParams& params,
                            cv::Rect rect, cv::Mat& blocked);

// How far (C-space cells) a raw change can move blocked flags.
int CSpaceInfluence(const CSpaceParams& params);

}  // namespace floornav::planning::internal
