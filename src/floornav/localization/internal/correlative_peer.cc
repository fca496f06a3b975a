#include "floornav/localization/internal/correlative_peer.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>
#include <utility>

namespace floornav::localization::internal {
namespace {

constexpr double kCellM = 0.1;
constexpr double kSigmaM = 0.15;
constexpr double kFreeClearM = 0.3;
constexpr int kFreeScore = -50;
constexpr double kPointSpacingM = 0.2;
constexpr double kYawStepDeg = 2.0;
// Block sides of the whole-map search, in cells (0.2 m to 6.4 m).
const std::vector<int> kBlocks = {2, 4, 8, 16, 32, 64};

// Each point rotated by yaw, in whole cells.
void RotatedCells(const std::vector<Point2>& points, double yaw, double res, std::vector<int>& xs,
                  std::vector<int>& ys) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  xs.clear();
  ys.clear();
  for (const Point2& p : points) {
    xs.push_back(static_cast<int>(std::lround((c * p.x - s * p.y) / res)));
    ys.push_back(static_cast<int>(std::lround((s * p.x + c * p.y) / res)));
  }
}

}  // namespace

int MaxPooledCorrelativeSearch::Level::At(int x, int y) const {
  const int px = x + pad, py = y + pad;
  if (static_cast<unsigned>(px) >= static_cast<unsigned>(grid.cols) ||
      static_cast<unsigned>(py) >= static_cast<unsigned>(grid.rows))
    return 0;
  return grid.at<std::int16_t>(py, px);
}

MaxPooledCorrelativeSearch::MaxPooledCorrelativeSearch(cv::Mat scores, double resolution_m,
                                                       std::vector<int> blocks)
    : resolution_m_(resolution_m) {
  levels_.push_back({std::move(scores), 1, 0});
  const cv::Mat fine = levels_.front().grid;  // a header: levels_ grows below
  for (const int side : blocks) {
    // Zeros around the grid, then the maximum over a side x side kernel anchored at its
    // top-left corner: padded (x, y) is the maximum over [x - pad, x - pad + side)^2.
    const int pad = side - 1;
    cv::Mat padded;
    cv::copyMakeBorder(fine, padded, pad, pad, pad, pad, cv::BORDER_CONSTANT, 0);
    cv::Mat pooled;
    cv::dilate(padded, pooled, cv::Mat::ones(side, side, CV_8U), {0, 0}, 1, cv::BORDER_CONSTANT, 0);
    levels_.push_back(
        {pooled(cv::Rect(0, 0, fine.cols + pad, fine.rows + pad)).clone(), side, pad});
  }
}

int MaxPooledCorrelativeSearch::Score(const PeerQuery& q, double yaw, int tx, int ty) const {
  std::vector<int> xs, ys;
  RotatedCells(q.points, yaw, resolution_m_, xs, ys);
  int sum = 0;
  for (std::size_t i = 0; i < xs.size(); ++i) sum += levels_[0].At(tx + xs[i], ty + ys[i]);
  return sum;
}

PeerBest MaxPooledCorrelativeSearch::Search(const PeerQuery& q) const {
  PeerBest best;
  best.score = INT_MIN;
  std::vector<std::vector<int>> xs(q.yaws.size()), ys(q.yaws.size());
  for (std::size_t j = 0; j < q.yaws.size(); ++j) {
    RotatedCells(q.points, q.yaws[j], resolution_m_, xs[j], ys[j]);
  }
  struct Node {
    int bound, yaw, level, x, y;  // translations [x, x + side) x [y, y + side) of the level
  };
  auto bound = [&](int yaw, int level, int x, int y) {
    const Level& l = levels_[level];
    int sum = 0;
    for (std::size_t i = 0; i < xs[yaw].size(); ++i) sum += l.At(x + xs[yaw][i], y + ys[yaw][i]);
    return sum;
  };
  const int top = static_cast<int>(levels_.size()) - 1;
  const int top_side = levels_[top].side;
  std::vector<Node> roots;
  for (int j = 0; j < static_cast<int>(q.yaws.size()); ++j) {
    for (int y = q.y0; y <= q.y1; y += top_side) {
      for (int x = q.x0; x <= q.x1; x += top_side)
        roots.push_back({bound(j, top, x, y), j, top, x, y});
    }
  }
  std::sort(roots.begin(), roots.end(),
            [](const Node& a, const Node& b) { return a.bound > b.bound; });
  std::vector<Node> stack, children;
  for (const Node& root : roots) {
    if (root.bound <= best.score) break;  // sorted: no later root can do better
    stack.push_back(root);
    while (!stack.empty()) {
      const Node n = stack.back();
      stack.pop_back();
      if (n.bound <= best.score) continue;
      if (n.level == 0) {
        best = {n.x, n.y, q.yaws[n.yaw], n.bound};
        continue;
      }
      const int side = levels_[n.level].side, child_side = levels_[n.level - 1].side;
      children.clear();
      for (int y = n.y; y < n.y + side && y <= q.y1; y += child_side) {
        for (int x = n.x; x < n.x + side && x <= q.x1; x += child_side) {
          const int b = bound(n.yaw, n.level - 1, x, y);
          if (b > best.score) children.push_back({b, n.yaw, n.level - 1, x, y});
        }
      }
      // Worst first on the stack, so the best child is expanded next.
      std::sort(children.begin(), children.end(),
                [](const Node& a, const Node& b) { return a.bound < b.bound; });
      stack.insert(stack.end(), children.begin(), children.end());
    }
  }
  return best;
}

namespace {

mapping::GridGeometry SearchGeometry(const mapping::OccupancyGrid& global) {
  const auto& g = global.geometry();
  mapping::GridGeometry s;
  s.resolution_m = kCellM;
  s.origin = g.origin;
  s.width = static_cast<int>(std::ceil(g.width_m() / kCellM));
  s.height = static_cast<int>(std::ceil(g.height_m() / kCellM));
  return s;
}

// Scores of the search cells, from the distance of each global cell to the nearest occupied
// one (each search cell takes the global cell under its centre).
cv::Mat MapScores(const mapping::OccupancyGrid& global, const mapping::GridGeometry& s) {
  const auto& g = global.geometry();
  cv::Mat not_wall(g.height, g.width, CV_8U);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x)
      not_wall.at<std::uint8_t>(y, x) = global.at(x, y) == mapping::CellState::kOccupied ? 0 : 255;
  cv::Mat distance;
  cv::distanceTransform(not_wall, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  cv::Mat scores(s.height, s.width, CV_16S, cv::Scalar(0));
  for (int y = 0; y < s.height; ++y) {
    for (int x = 0; x < s.width; ++x) {
      const Point2 centre = s.CellCenter({x, y});
      const int gx = static_cast<int>(std::floor((centre.x - g.origin.x) / g.resolution_m));
      const int gy = static_cast<int>(std::floor((centre.y - g.origin.y) / g.resolution_m));
      if (gx < 0 || gy < 0 || gx >= g.width || gy >= g.height) continue;
      const double d = distance.at<float>(gy, gx) * g.resolution_m;
      int score = 0;
      if (d < 3 * kSigmaM) {
        score = static_cast<int>(std::lround(100.0 * std::exp(-d * d / (2 * kSigmaM * kSigmaM))));
      } else if (global.at(gx, gy) == mapping::CellState::kFree && d > kFreeClearM) {
        score = kFreeScore;
      }
      scores.at<std::int16_t>(y, x) = static_cast<std::int16_t>(score);
    }
  }
  return scores;
}

// Occupied cells with a free 4-neighbour, one per kPointSpacingM square, in metres.
std::vector<Point2> WallPoints(const mapping::OccupancyGrid& local) {
  const auto& g = local.geometry();
  auto is = [&](int x, int y, mapping::CellState state) {
    return x >= 0 && y >= 0 && x < g.width && y < g.height && local.at(x, y) == state;
  };
  std::map<std::pair<int, int>, Point2> kept;
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      if (!is(x, y, mapping::CellState::kOccupied)) continue;
      const bool surface =
          is(x + 1, y, mapping::CellState::kFree) || is(x - 1, y, mapping::CellState::kFree) ||
          is(x, y + 1, mapping::CellState::kFree) || is(x, y - 1, mapping::CellState::kFree);
      if (!surface) continue;
      const Point2 p = g.CellCenter({x, y});
      const std::pair<int, int> bin{static_cast<int>(std::floor(p.x / kPointSpacingM)),
                                    static_cast<int>(std::floor(p.y / kPointSpacingM))};
      kept.emplace(bin, p);
    }
  }
  std::vector<Point2> points;
  for (const auto& [bin, p] : kept) points.push_back(p);
  return points;
}

}  // namespace

MapCorrelativePeer::MapCorrelativePeer(const mapping::OccupancyGrid& global)
    : search_(SearchGeometry(global)), search_grid_(MapScores(global, search_), kCellM, kBlocks) {}

Pose2 MapCorrelativePeer::Match(const mapping::OccupancyGrid& local) const {
  const std::vector<Point2> walls = WallPoints(local);
  if (walls.empty()) return {};
  Point2 centre;
  for (const Point2& p : walls) centre += p;
  centre = centre / static_cast<double>(walls.size());
  PeerQuery q;
  for (const Point2& p : walls) q.points.push_back(p - centre);
  const int steps = static_cast<int>(std::lround(360.0 / kYawStepDeg));
  for (int k = 0; k < steps; ++k) q.yaws.push_back(DegToRad(k * kYawStepDeg) - kPi);
  q.x0 = 0;
  q.x1 = search_.width - 1;
  q.y0 = 0;
  q.y1 = search_.height - 1;
  const PeerBest best = search_grid_.Search(q);
  const Point2 landed = search_.CellCenter({best.tx, best.ty});
  const double c = std::cos(best.yaw), s = std::sin(best.yaw);
  const Point2 rotated{c * centre.x - s * centre.y, s * centre.x + c * centre.y};
  return {landed.x - rotated.x, landed.y - rotated.y, best.yaw};
}

}  // namespace floornav::localization::internal
