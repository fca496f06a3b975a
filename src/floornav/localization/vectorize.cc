// Vectorization (walls -> segments) and angle extraction; see map_matcher.h for conventions.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "floornav/localization/internal/wall_mask.h"
#include "floornav/localization/map_matcher.h"

namespace floornav::localization {
namespace {

using mapping::CellState;
using mapping::OccupancyGrid;

// Distance from p to the segment a-b (to the point a when a == b).
double PointSegmentDistance(Point2 p, Point2 a, Point2 b) {
  const Point2 ab = b - a;
  const double len2 = SquaredNorm(ab);
  if (len2 <= 0) return Distance(p, a);
  const double t = std::clamp(Dot(p - a, ab) / len2, 0.0, 1.0);
  return Distance(p, a + t * ab);
}

// Largest distance of points[first+1 .. last-1] from the chord first-last, and where.
std::pair<double, int> FarthestFromChord(const std::vector<Point2>& pts, int first, int last) {
  double best = -1;
  int where = -1;
  for (int i = first + 1; i < last; ++i) {
    const double d = PointSegmentDistance(pts[i], pts[first], pts[last]);
    if (d > best) {
      best = d;
      where = i;
    }
  }
  return {best, where};
}

}  // namespace

std::vector<int> SplitAndMerge(const std::vector<Point2>& pts, double tolerance) {
  const int n = static_cast<int>(pts.size());
  std::vector<int> breaks;
  if (n < 2) return breaks;
  // Split (iterative Douglas-Peucker).
  std::vector<char> is_break(n, 0);
  is_break[0] = is_break[n - 1] = 1;
  std::vector<std::pair<int, int>> stack = {{0, n - 1}};
  while (!stack.empty()) {
    const auto [a, b] = stack.back();
    stack.pop_back();
    if (b - a < 2) continue;
    const auto [d, where] = FarthestFromChord(pts, a, b);
    if (d > tolerance) {
      is_break[where] = 1;
      stack.push_back({a, where});
      stack.push_back({where, b});
    }
  }
  for (int i = 0; i < n; ++i) {
    if (is_break[i]) breaks.push_back(i);
  }
  // Merge neighbours whose union still fits one chord.
  bool changed = true;
  while (changed && breaks.size() > 2) {
    changed = false;
    for (std::size_t k = 1; k + 1 < breaks.size(); ++k) {
      if (FarthestFromChord(pts, breaks[k - 1], breaks[k + 1]).first <= tolerance) {
        breaks.erase(breaks.begin() + static_cast<std::ptrdiff_t>(k));
        changed = true;
        break;
      }
    }
  }
  return breaks;
}

Segment FitSegment(const std::vector<Point2>& pts, int first, int last) {
  const int count = last - first + 1;
  Point2 mean;
  for (int i = first; i <= last; ++i) mean += pts[i];
  mean = mean / count;
  double sxx = 0, sxy = 0, syy = 0;
  for (int i = first; i <= last; ++i) {
    const Point2 d = pts[i] - mean;
    sxx += d.x * d.x;
    sxy += d.x * d.y;
    syy += d.y * d.y;
  }
  const double theta = 0.5 * std::atan2(2 * sxy, sxx - syy);
  Point2 u{std::cos(theta), std::sin(theta)};
  const Point2 chord = pts[last] - pts[first];
  if (Dot(u, chord) < 0) u = -u;
  Segment s;
  s.start = mean + Dot(pts[first] - mean, u) * u;
  s.end = mean + Dot(pts[last] - mean, u) * u;
  return s;
}

namespace internal {

int WallReachCells(double wall_reach_m, double resolution_m) {
  return std::max(0, static_cast<int>(std::lround(wall_reach_m / resolution_m)));
}

std::vector<std::uint8_t> WallMask(const OccupancyGrid& grid, int reach) {
  const int w = grid.width(), h = grid.height();
  const auto& cells = grid.cells();
  std::vector<std::uint8_t> wall(static_cast<std::size_t>(w) * h, 0);
  std::vector<std::uint8_t> row_max(wall.size(), 0);
  auto at = [w](int x, int y) { return static_cast<std::size_t>(y) * w + x; };
  for (int y = 0; y < h; ++y) {
    int last = -1000000;
    for (int x = 0; x < w; ++x) {
      if (cells[at(x, y)] == CellState::kOccupied) last = x;
      if (x - last <= reach) row_max[at(x, y)] = 1;
    }
    last = 1000000;
    for (int x = w - 1; x >= 0; --x) {
      if (cells[at(x, y)] == CellState::kOccupied) last = x;
      if (last - x <= reach) row_max[at(x, y)] = 1;
    }
  }
  for (int x = 0; x < w; ++x) {
    int last = -1000000;
    for (int y = 0; y < h; ++y) {
      if (row_max[at(x, y)]) last = y;
      if (y - last <= reach && cells[at(x, y)] != CellState::kFree) wall[at(x, y)] = 1;
    }
    last = 1000000;
    for (int y = h - 1; y >= 0; --y) {
      if (row_max[at(x, y)]) last = y;
      if (last - y <= reach && cells[at(x, y)] != CellState::kFree) wall[at(x, y)] = 1;
    }
  }
  return wall;
}

std::vector<std::uint8_t> ChamferDistance(const std::vector<std::uint8_t>& mask, int w, int h) {
  std::vector<std::uint8_t> d(mask.size(), 255);
  auto at = [w](int x, int y) { return static_cast<std::size_t>(y) * w + x; };
  auto relax = [&](std::size_t i, int x, int y, int cost) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    const int v = d[at(x, y)] + cost;
    if (v < d[i]) d[i] = static_cast<std::uint8_t>(v);
  };
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (mask[i]) d[i] = 0;
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = at(x, y);
      relax(i, x - 1, y, 3);
      relax(i, x, y - 1, 3);
      relax(i, x - 1, y - 1, 4);
      relax(i, x + 1, y - 1, 4);
    }
  }
  for (int y = h - 1; y >= 0; --y) {
    for (int x = w - 1; x >= 0; --x) {
      const std::size_t i = at(x, y);
      relax(i, x + 1, y, 3);
      relax(i, x, y + 1, 3);
      relax(i, x + 1, y + 1, 4);
      relax(i, x - 1, y + 1, 4);
    }
  }
  return d;
}

}  // namespace internal

std::vector<Segment> Vectorize(const OccupancyGrid& grid, const LocalizerOptions& options) {
  std::vector<Segment> segments;
  const int w = grid.width();
  const int h = grid.height();
  if (w <= 0 || h <= 0) return segments;
  const auto& cells = grid.cells();
  auto state = [&](int x, int y) {
    if (x < 0 || y < 0 || x >= w || y >= h) return CellState::kUnknown;
    return cells[static_cast<std::size_t>(y) * w + x];
  };
  // Directed cell edges between an occupied cell and a free 4-neighbour, free on the left.
  // Corners are lattice points (cx, cy), cx in [0, w], cy in [0, h].
  const int cw = w + 1;
  struct Edge {
    int from;
    int to;
    int dir;  // 0 +x, 1 +y, 2 -x, 3 -y
  };
  // Wall cells: not free and within wall_reach of an occupied cell (real maps draw walls as
  // dotted or grey lines: the free space's edge is the reliable wall surface).
  const std::vector<std::uint8_t> wall =
      internal::WallMask(grid, internal::WallReachCells(options.wall_reach_m, grid.resolution_m()));
  std::vector<Edge> edges;
  static constexpr std::array<std::array<int, 2>, 4> kNeighbours = {
      {{0, 1}, {-1, 0}, {0, -1}, {1, 0}}};
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      if (!wall[i]) continue;
      for (const auto& n : kNeighbours) {
        if (state(x + n[0], y + n[1]) != CellState::kFree) continue;
        // Direction = the neighbour offset turned clockwise, so the free cell is on the left.
        const int dx = n[1];
        const int dy = -n[0];
        // Edge midpoint in doubled corner coordinates: 2*(x + 0.5 + n/2).
        const int mx2 = 2 * x + 1 + n[0];
        const int my2 = 2 * y + 1 + n[1];
        const int sx = (mx2 - dx) / 2, sy = (my2 - dy) / 2;
        const int ex = (mx2 + dx) / 2, ey = (my2 + dy) / 2;
        const int dir = dx == 1 ? 0 : dy == 1 ? 1 : dx == -1 ? 2 : 3;
        edges.push_back({sy * cw + sx, ey * cw + ex, dir});
      }
    }
  }
  if (edges.empty()) return segments;
  // Outgoing edges per corner (at most two, at diagonal "saddle" corners).
  std::unordered_map<int, std::array<int, 2>> out;
  std::unordered_map<int, int> in_degree;
  out.reserve(edges.size() * 2);
  in_degree.reserve(edges.size() * 2);
  for (int i = 0; i < static_cast<int>(edges.size()); ++i) {
    auto [it, inserted] = out.try_emplace(edges[i].from, std::array<int, 2>{-1, -1});
    (it->second[0] < 0 ? it->second[0] : it->second[1]) = i;
    ++in_degree[edges[i].to];
  }
  std::vector<char> used(edges.size(), 0);
  const double res = grid.resolution_m();
  const Point2 origin = grid.geometry().origin;
  auto corner_point = [&](int c) {
    return Point2{origin.x + (c % cw) * res, origin.y + (c / cw) * res};
  };
  const double tolerance = std::max(options.fit_tolerance_m, 0.75 * res);
  std::vector<Point2> pts;
  int chain_id = 0;
  auto trace = [&](int first_edge) {
    pts.clear();
    pts.push_back(corner_point(edges[first_edge].from));
    int e = first_edge;
    while (e >= 0 && !used[e]) {
      used[e] = 1;
      pts.push_back(corner_point(edges[e].to));
      const auto it = out.find(edges[e].to);
      int next = -1;
      if (it != out.end()) {
        // At a saddle prefer the right turn: it hugs the occupied cells, so diagonal walls
        // stay one chain.
        int best_rank = 99;
        for (int cand : it->second) {
          if (cand < 0 || used[cand]) continue;
          const int turn = (edges[cand].dir - edges[e].dir + 4) % 4;  // 0 straight,1 L,3 R
          const int rank = turn == 3 ? 0 : turn == 0 ? 1 : 2;
          if (rank < best_rank) {
            best_rank = rank;
            next = cand;
          }
        }
      }
      e = next;
    }
    if (pts.size() < 3) return;
    const std::vector<int> breaks = SplitAndMerge(pts, tolerance);
    for (std::size_t k = 0; k + 1 < breaks.size(); ++k) {
      Segment s = FitSegment(pts, breaks[k], breaks[k + 1]);
      if (s.length_m() < options.min_segment_length_m) continue;
      s.chain = chain_id;
      segments.push_back(s);
    }
    ++chain_id;
  };
  // Open chains first (they start where a wall meets unknown space), then closed loops.
  for (int i = 0; i < static_cast<int>(edges.size()); ++i) {
    if (!used[i] && in_degree.find(edges[i].from) == in_degree.end()) trace(i);
  }
  for (int i = 0; i < static_cast<int>(edges.size()); ++i) {
    if (!used[i]) trace(i);
  }
  return segments;
}

std::vector<Angle> ExtractAngles(const std::vector<Segment>& segments,
                                 const LocalizerOptions& options) {
  std::vector<Angle> angles;
  const double join = options.join_distance_m;
  if (segments.empty() || !(join > 0)) return angles;
  // Bucket the segments' start points.
  std::unordered_map<std::int64_t, std::vector<int>> buckets;
  auto key = [&](int ix, int iy) {
    return (static_cast<std::int64_t>(ix) << 32) ^ static_cast<std::uint32_t>(iy);
  };
  for (int i = 0; i < static_cast<int>(segments.size()); ++i) {
    const Point2 p = segments[i].start;
    buckets[key(static_cast<int>(std::floor(p.x / join)), static_cast<int>(std::floor(p.y / join)))]
        .push_back(i);
  }
  const double parallel_sin = std::sin(DegToRad(25.0));
  for (int a = 0; a < static_cast<int>(segments.size()); ++a) {
    const Segment& sa = segments[a];
    const Point2 end = sa.end;
    const int bx = static_cast<int>(std::floor(end.x / join));
    const int by = static_cast<int>(std::floor(end.y / join));
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const auto it = buckets.find(key(bx + dx, by + dy));
        if (it == buckets.end()) continue;
        for (int b : it->second) {
          if (b == a) continue;
          const Segment& sb = segments[b];
          const Point2 gap = sb.start - end;
          const double gap_len = Norm(gap);
          if (gap_len > join) continue;
          const double dir_a = sa.direction_rad();
          const double dir_b = sb.direction_rad();
          double turn = AngleDifference(dir_b, dir_a);  // counter-clockwise positive
          if (std::abs(turn) > DegToRad(135) && gap_len > 1e-9) {
            // Nearly reversed: the side the gap lies on tells a wall tip (right turn) from
            // a narrow slot (left turn).
            const Point2 da{std::cos(dir_a), std::sin(dir_a)};
            const double side = Cross(da, gap);
            if (turn > 0 && side < 0) turn -= 2 * kPi;
            if (turn < 0 && side > 0) turn += 2 * kPi;
          }
          Angle angle;
          angle.first = a;
          angle.second = b;
          angle.amplitude_deg = std::clamp(180.0 - RadToDeg(turn), 0.0, 360.0);
          // Vertex: the crossing of the two lines when they are not nearly parallel and the
          // crossing lies near both ends; otherwise the middle of the gap.
          Point2 vertex = 0.5 * (end + sb.start);
          const Point2 ua{std::cos(dir_a), std::sin(dir_a)};
          const Point2 ub{std::cos(dir_b), std::sin(dir_b)};
          const double denom = Cross(ua, ub);
          if (std::abs(denom) > parallel_sin) {
            const double t = Cross(sb.start - sa.start, ub) / denom;
            const Point2 x = sa.start + t * ua;
            if (Distance(x, end) <= 2 * join && Distance(x, sb.start) <= 2 * join) vertex = x;
          }
          angle.vertex = vertex;
          angle.orientation_rad = NormalizeAngle(dir_b + DegToRad(angle.amplitude_deg) / 2);
          angles.push_back(angle);
        }
      }
    }
  }
  return angles;
}

}  // namespace floornav::localization
