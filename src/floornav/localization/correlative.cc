// Correlative search (see internal/correlative.h and map_matcher.h, step 3b).
#include "floornav/localization/internal/correlative.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace floornav::localization::internal {

ScorePyramid BuildPyramid(std::vector<std::int8_t> base, int width, int height, int levels) {
  ScorePyramid p;
  p.width = width;
  p.height = height;
  p.levels.push_back(std::move(base));
  // Outside the grid counts 0 (unknown): the pooled maxima see it too.
  auto get = [&](const std::vector<std::int8_t>& g, int x, int y) -> int {
    if (x >= width || y >= height) return 0;
    return g[static_cast<std::size_t>(y) * width + x];
  };
  for (int k = 1; k < levels; ++k) {
    const std::vector<std::int8_t>& prev = p.levels.back();
    const int h = 1 << (k - 1);
    std::vector<std::int8_t> next(prev.size());
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const int m = std::max(
            {get(prev, x, y), get(prev, x + h, y), get(prev, x, y + h), get(prev, x + h, y + h)});
        next[static_cast<std::size_t>(y) * width + x] = static_cast<std::int8_t>(m);
      }
    }
    p.levels.push_back(std::move(next));
  }
  return p;
}

namespace {

struct Offsets {
  double yaw;
  std::vector<int> wx, wy;  // wall points' cell offsets from the centre cell
  std::vector<int> fx, fy;  // free points'
};

// Each point rotated by yaw, in whole cells of size res: (xs[i], ys[i]).
void RotatedCells(const std::vector<Point2>& points, double yaw, double res, std::vector<int>& xs,
                  std::vector<int>& ys) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  for (const Point2& p : points) {
    xs.push_back(static_cast<int>(std::lround((c * p.x - s * p.y) / res)));
    ys.push_back(static_cast<int>(std::lround((s * p.x + c * p.y) / res)));
  }
}

struct Node {
  int yaw;
  int level;
  int tx, ty;
  int bound;
};

}  // namespace

std::vector<CorrelativePose> SearchCorrelative(const ScorePyramid& walls, const ScorePyramid& free,
                                               const mapping::GridGeometry& g,
                                               const CorrelativeQuery& q) {
  std::vector<CorrelativePose> kept;
  if (q.wall_points.empty() || q.yaws.empty() || q.x1 < q.x0 || q.y1 < q.y0 || walls.levels.empty())
    return kept;
  const double res = g.resolution_m;
  std::vector<Offsets> offsets(q.yaws.size());
  for (std::size_t j = 0; j < q.yaws.size(); ++j) {
    Offsets& o = offsets[j];
    o.yaw = q.yaws[j];
    RotatedCells(q.wall_points, o.yaw, res, o.wx, o.wy);
    RotatedCells(q.free_points, o.yaw, res, o.fx, o.fy);
  }
  const int top = static_cast<int>(walls.levels.size()) - 1;
  // Inner nodes are bounded by the wall points alone (the free points only subtract); leaves
  // get the exact score.
  auto bound = [&](int yaw, int level, int tx, int ty) {
    const Offsets& o = offsets[yaw];
    int sum = 0;
    for (std::size_t i = 0; i < o.wx.size(); ++i)
      sum += walls.at(level, tx + o.wx[i], ty + o.wy[i]);
    if (level == 0) {
      for (std::size_t i = 0; i < o.fx.size(); ++i) sum += free.at(0, tx + o.fx[i], ty + o.fy[i]);
    }
    return sum;
  };
  auto same = [&](const CorrelativePose& a, const CorrelativePose& b) {
    return Distance(a.centre, b.centre) < q.distinct_xy_m &&
           std::abs(AngleDifference(a.yaw, b.yaw)) < q.distinct_yaw_rad;
  };
  const auto by_score = [](const CorrelativePose& a, const CorrelativePose& b) {
    return a.score > b.score;
  };
  // Keeps the q.keep best mutually distinct poses, best first.
  auto insert = [&](const CorrelativePose& p) {
    const auto e = std::find_if(kept.begin(), kept.end(),
                                [&](const CorrelativePose& k) { return same(k, p); });
    if (e != kept.end()) {
      if (p.score > e->score) *e = p;
    } else {
      kept.push_back(p);
    }
    std::sort(kept.begin(), kept.end(), by_score);
    if (static_cast<int>(kept.size()) > q.keep) kept.pop_back();
  };
  auto pruned = [&](int b) {
    if (b < q.min_score) return true;
    return static_cast<int>(kept.size()) >= q.keep && b <= kept.back().score;
  };
  const int block = 1 << top;
  std::vector<Node> roots;
  for (int j = 0; j < static_cast<int>(offsets.size()); ++j) {
    for (int ty = q.y0; ty <= q.y1; ty += block) {
      for (int tx = q.x0; tx <= q.x1; tx += block) {
        const int b = bound(j, top, tx, ty);
        if (b >= q.min_score) roots.push_back({j, top, tx, ty, b});
      }
    }
  }
  std::sort(roots.begin(), roots.end(),
            [](const Node& a, const Node& b) { return a.bound > b.bound; });
  // Depth first, best child first.
  std::vector<Node> stack;
  for (const Node& root : roots) {
    if (pruned(root.bound)) continue;
    stack.push_back(root);
    while (!stack.empty()) {
      const Node n = stack.back();
      stack.pop_back();
      if (pruned(n.bound)) continue;
      if (n.level == 0) {
        CorrelativePose p;
        p.centre = {g.origin.x + (n.tx + 0.5) * res, g.origin.y + (n.ty + 0.5) * res};
        p.yaw = offsets[n.yaw].yaw;
        p.score = n.bound;
        insert(p);
        continue;
      }
      const int h = 1 << (n.level - 1);
      Node children[4];
      int count = 0;
      for (int dy = 0; dy < 2; ++dy) {
        for (int dx = 0; dx < 2; ++dx) {
          const int tx = n.tx + dx * h, ty = n.ty + dy * h;
          if (tx > q.x1 || ty > q.y1) continue;
          children[count++] = {n.yaw, n.level - 1, tx, ty, bound(n.yaw, n.level - 1, tx, ty)};
        }
      }
      // Pushed worst first so the best child is expanded next.
      for (int i = 1; i < count; ++i) {
        for (int k = i; k > 0 && children[k].bound < children[k - 1].bound; --k)
          std::swap(children[k], children[k - 1]);
      }
      for (int k = 0; k < count; ++k) {
        if (!pruned(children[k].bound)) stack.push_back(children[k]);
      }
    }
  }
  return kept;
}

}  // namespace floornav::localization::internal
