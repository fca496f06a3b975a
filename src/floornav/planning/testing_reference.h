// Test-only references, written independently of the planner: exact segment-versus-cell checks
// and distances, for collision and visibility tests.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "floornav/core/geometry.h"

namespace floornav::planning::testing {

using BlockedFn = std::function<bool(int cx, int cy)>;  // true outside the grid too

// Whether segment a-b (lattice coordinates) meets the open square of cell (cx, cy).
inline bool SegmentMeetsOpenCell(Point2 a, Point2 b, int cx, int cy) {
  double t0 = 0.0, t1 = 1.0;
  const double lo[2] = {double(cx), double(cy)};
  const double pa[2] = {a.x, a.y}, d[2] = {b.x - a.x, b.y - a.y};
  for (int k = 0; k < 2; ++k) {
    if (d[k] == 0.0) {
      if (!(pa[k] > lo[k] && pa[k] < lo[k] + 1)) return false;
      continue;
    }
    double ta = (lo[k] - pa[k]) / d[k], tb = (lo[k] + 1 - pa[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 < t1;
}

// GPPC any-angle visibility, by brute force over every cell of the bounding box.
inline bool ReferenceVisible(const BlockedFn& blocked, Point2 a, Point2 b) {
  const int x0 = static_cast<int>(std::floor(std::min(a.x, b.x))) - 1;
  const int x1 = static_cast<int>(std::ceil(std::max(a.x, b.x))) + 1;
  const int y0 = static_cast<int>(std::floor(std::min(a.y, b.y))) - 1;
  const int y1 = static_cast<int>(std::ceil(std::max(a.y, b.y))) + 1;
  for (int cy = y0; cy <= y1; ++cy) {
    for (int cx = x0; cx <= x1; ++cx) {
      if (blocked(cx, cy) && SegmentMeetsOpenCell(a, b, cx, cy)) return false;
    }
  }
  const Point2 d = b - a;
  // Interior lattice points on the segment: pinches and runs along doubly blocked edges.
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const Point2 p{double(x), double(y)};
      if (Cross(d, p - a) != 0.0) continue;
      const double t = Dot(p - a, d) / Dot(d, d);
      if (t <= 0.0 || t >= 1.0) continue;
      const bool ll = blocked(x - 1, y - 1), lr = blocked(x, y - 1), ul = blocked(x - 1, y),
                 ur = blocked(x, y);
      if ((ll && ur) || (lr && ul)) return false;
    }
  }
  if (d.x == 0.0 || d.y == 0.0) {
    // Along a grid line: every unit edge it covers must have a free side.
    const bool horizontal = d.y == 0.0;
    const double fixed = horizontal ? a.y : a.x;
    if (fixed == std::floor(fixed)) {
      const int line = static_cast<int>(fixed);
      const double lo = horizontal ? std::min(a.x, b.x) : std::min(a.y, b.y);
      const double hi = horizontal ? std::max(a.x, b.x) : std::max(a.y, b.y);
      for (int c = static_cast<int>(std::floor(lo)); c < hi; ++c) {
        if (std::min(hi, c + 1.0) - std::max(lo, double(c)) <= 0) continue;
        const bool s1 = horizontal ? blocked(c, line) : blocked(line, c);
        const bool s2 = horizontal ? blocked(c, line - 1) : blocked(line - 1, c);
        if (s1 && s2) return false;
      }
    }
  }
  return true;
}

inline double PointSegmentDistance(Point2 p, Point2 a, Point2 b) {
  const Point2 d = b - a;
  const double len2 = Dot(d, d);
  const double t = len2 > 0 ? std::clamp(Dot(p - a, d) / len2, 0.0, 1.0) : 0.0;
  return Distance(p, a + d * t);
}

inline bool SegmentsIntersect(Point2 a, Point2 b, Point2 c, Point2 d) {
  const double d1 = Cross(b - a, c - a), d2 = Cross(b - a, d - a);
  const double d3 = Cross(d - c, a - c), d4 = Cross(d - c, b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)) && d1 != 0 && d2 != 0 && d3 != 0 &&
         d4 != 0;
}

// Distance from segment a-b to the closed axis-aligned square [x0, x0+s] x [y0, y0+s].
inline double SegmentSquareDistance(Point2 a, Point2 b, double x0, double y0, double s) {
  auto inside = [&](Point2 p) { return p.x >= x0 && p.x <= x0 + s && p.y >= y0 && p.y <= y0 + s; };
  if (inside(a) || inside(b)) return 0.0;
  const Point2 c[4] = {{x0, y0}, {x0 + s, y0}, {x0 + s, y0 + s}, {x0, y0 + s}};
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 4; ++i) {
    const Point2 p = c[i], q = c[(i + 1) % 4];
    if (SegmentsIntersect(a, b, p, q)) return 0.0;
    best = std::min({best, PointSegmentDistance(p, a, b), PointSegmentDistance(q, a, b),
                     PointSegmentDistance(a, p, q), PointSegmentDistance(b, p, q)});
  }
  return best;
}

}  // namespace floornav::planning::testing
