// Benchmark peers of the localization search (localization_bench and its test only): the
// straightforward correlative matcher a competent engineer would write, independent of
// floornav's matcher. Olson's multi-resolution correlative matching: for each block side of
// `blocks` (1 < b1 < b2 < ..., each dividing the next) a max-pooled copy of the score grid
// (cv::dilate) bounds the score of every translation in a block; the top blocks of every yaw
// are visited best bound first, depth first into the next smaller blocks, and a branch is cut
// as soon as its bound cannot beat the best exact score found. With one block side it is the
// two-level search (blocks, then their cells).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::localization::internal {

struct PeerQuery {
  std::vector<Point2> points;  // metres, relative to the rotation centre
  std::vector<double> yaws;
  // Cells where the rotation centre may land: [x0, x1] x [y0, y1] of the score grid.
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;
};

struct PeerBest {
  int tx = 0, ty = 0;  // the rotation centre's cell
  double yaw = 0;
  int score = 0;  // sum of the points' cell scores; INT_MIN when nothing was searched
};

class MaxPooledCorrelativeSearch {
 public:
  // `scores`: CV_16SC1 per-cell scores (row y = grid row y; outside the grid counts 0), cells of
  // `resolution_m`; `blocks`: the coarse levels' block sides in cells, increasing.
  MaxPooledCorrelativeSearch(cv::Mat scores, double resolution_m, std::vector<int> blocks);
  // The best pose exactly (a point lands in cell (tx + lround(x / res), ty + lround(y / res))
  // after rotation by yaw); ties keep the first found.
  PeerBest Search(const PeerQuery& query) const;
  // The exact score of one pose.
  int Score(const PeerQuery& query, double yaw, int tx, int ty) const;

 private:
  // Level 0 is the scores; level k >= 1 holds at (x + pad_k, y + pad_k) the maximum of the
  // scores over [x, x + side_k)^2, for x from -pad_k = -(side_k - 1) on (outside counts 0).
  struct Level {
    cv::Mat grid;  // CV_16SC1
    int side = 1, pad = 0;
    int At(int x, int y) const;
  };
  std::vector<Level> levels_;
  double resolution_m_;
};

// The whole-map peer of MapMatcher::Match: scores from the global map (a wall within sigma:
// 100 exp(-d^2 / 2 sigma^2); known free space farther than 0.3 m from any wall: -50; unknown
// 0) on 0.1 m cells, the local map's wall cells (occupied next to free, one per 0.2 m) as the
// points, every 2 degrees of yaw, every cell of the map for the local centroid; blocks of 2 to
// 64 cells.
class MapCorrelativePeer {
 public:
  explicit MapCorrelativePeer(const mapping::OccupancyGrid& global);
  // T_global_local of the best pose (identity when the local map has no wall cell).
  Pose2 Match(const mapping::OccupancyGrid& local) const;

 private:
  mapping::GridGeometry search_;  // the score grid's cells
  MaxPooledCorrelativeSearch search_grid_;
};

}  // namespace floornav::localization::internal
