#include "floornav/nav/grid_tools.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <queue>

#include "floornav/core/check.h"

namespace floornav::nav {

using mapping::CellIndex;
using mapping::CellState;
using mapping::GridGeometry;
using mapping::OccupancyGrid;

namespace {

struct Box {
  double min_x = std::numeric_limits<double>::infinity();
  double min_y = std::numeric_limits<double>::infinity();
  double max_x = -std::numeric_limits<double>::infinity();
  double max_y = -std::numeric_limits<double>::infinity();
  void Add(Point2 p) {
    min_x = std::min(min_x, p.x);
    min_y = std::min(min_y, p.y);
    max_x = std::max(max_x, p.x);
    max_y = std::max(max_y, p.y);
  }
  void Add(const GridGeometry& g) {
    if (g.width <= 0 || g.height <= 0) return;
    Add(g.origin);
    Add(g.origin + Point2{g.width_m(), g.height_m()});
  }
  bool Valid() const { return min_x <= max_x && min_y <= max_y; }
};

}  // namespace

OccupancyGrid ComposePlanningGrid(const OccupancyGrid* reference, const OccupancyGrid& live,
                                  const std::vector<Point2>& occupied,
                                  const std::vector<Point2>& include, double pad_m,
                                  double resolution_m, double chunk_m) {
  double res = resolution_m > 0 ? resolution_m : live.resolution_m();
  if (!(res > 0) && reference) res = reference->resolution_m();
  if (!(res > 0)) res = 0.05;
  Box box;
  box.Add(live.geometry());
  if (reference) box.Add(reference->geometry());
  for (Point2 p : include) {
    if (!IsFinite(p)) continue;
    box.Add(p - Point2{pad_m, pad_m});
    box.Add(p + Point2{pad_m, pad_m});
  }
  if (!box.Valid()) return OccupancyGrid(GridGeometry{1, 1, res, {}}, CellState::kUnknown);
  if (chunk_m > 0) {
    box.min_x = std::floor(box.min_x / chunk_m) * chunk_m;
    box.min_y = std::floor(box.min_y / chunk_m) * chunk_m;
    box.max_x = std::ceil(box.max_x / chunk_m) * chunk_m;
    box.max_y = std::ceil(box.max_y / chunk_m) * chunk_m;
  }
  // Snap the origin to the live grid's lattice so live cells copy one to one.
  Point2 anchor = live.geometry().width > 0 ? live.geometry().origin : Point2{0, 0};
  const double ox = anchor.x + std::floor((box.min_x - anchor.x) / res) * res;
  const double oy = anchor.y + std::floor((box.min_y - anchor.y) / res) * res;
  GridGeometry g;
  g.resolution_m = res;
  g.origin = {ox, oy};
  g.width = std::max(1, static_cast<int>(std::ceil((box.max_x - ox) / res - 1e-9)));
  g.height = std::max(1, static_cast<int>(std::ceil((box.max_y - oy) / res - 1e-9)));
  OccupancyGrid out(g, CellState::kUnknown);
  auto& cells = out.mutable_cells();
  if (reference && reference->width() > 0) {
    for (int y = 0; y < g.height; ++y) {
      for (int x = 0; x < g.width; ++x) {
        cells[static_cast<std::size_t>(y) * g.width + x] = reference->StateAt(g.CellCenter({x, y}));
      }
    }
  }
  const GridGeometry& lg = live.geometry();
  const bool same_res = std::abs(lg.resolution_m - res) < 1e-9;
  for (int y = 0; y < lg.height; ++y) {
    for (int x = 0; x < lg.width; ++x) {
      const CellState s = live.at(x, y);
      if (s == CellState::kUnknown) continue;
      const Point2 c = lg.CellCenter({x, y});
      const CellIndex ci = g.CellAt(c);
      if (!g.Contains(ci)) continue;
      auto& cell = cells[static_cast<std::size_t>(ci.y) * g.width + ci.x];
      // At a coarser resolution occupied wins over free.
      if (same_res || cell != CellState::kOccupied || s == CellState::kOccupied) cell = s;
    }
  }
  for (Point2 p : occupied) {
    const CellIndex ci = g.CellAt(p);
    if (g.Contains(ci)) out.set(ci, CellState::kOccupied);
  }
  return out;
}

std::vector<Frontier> FindFrontiers(const OccupancyGrid& grid, int min_size_cells) {
  const int w = grid.width();
  const int h = grid.height();
  std::vector<Frontier> result;
  if (w <= 0 || h <= 0) return result;
  const auto& cells = grid.cells();
  auto idx = [w](int x, int y) { return static_cast<std::size_t>(y) * w + x; };
  std::vector<std::uint8_t> is_frontier(cells.size(), 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (cells[idx(x, y)] != CellState::kFree) continue;
      bool unknown_next = false;
      const int dx[4] = {1, -1, 0, 0};
      const int dy[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4 && !unknown_next; ++k) {
        const int nx = x + dx[k];
        const int ny = y + dy[k];
        if (nx < 0 || ny < 0 || nx >= w || ny >= h) {
          unknown_next = true;
        } else if (cells[idx(nx, ny)] == CellState::kUnknown) {
          unknown_next = true;
        }
      }
      if (unknown_next) is_frontier[idx(x, y)] = 1;
    }
  }
  std::vector<std::uint8_t> seen(cells.size(), 0);
  std::deque<CellIndex> queue;
  std::vector<CellIndex> cluster;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!is_frontier[idx(x, y)] || seen[idx(x, y)]) continue;
      cluster.clear();
      queue.push_back({x, y});
      seen[idx(x, y)] = 1;
      while (!queue.empty()) {
        const CellIndex c = queue.front();
        queue.pop_front();
        cluster.push_back(c);
        for (int ddy = -1; ddy <= 1; ++ddy) {
          for (int ddx = -1; ddx <= 1; ++ddx) {
            const int nx = c.x + ddx;
            const int ny = c.y + ddy;
            if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
            if (!is_frontier[idx(nx, ny)] || seen[idx(nx, ny)]) continue;
            seen[idx(nx, ny)] = 1;
            queue.push_back({nx, ny});
          }
        }
      }
      if (static_cast<int>(cluster.size()) < min_size_cells) continue;
      Frontier f;
      f.size_cells = static_cast<int>(cluster.size());
      Point2 sum;
      f.cells.reserve(cluster.size());
      for (CellIndex c : cluster) {
        f.cells.push_back(grid.geometry().CellCenter(c));
        sum += f.cells.back();
      }
      f.centroid = sum / static_cast<double>(cluster.size());
      double best = std::numeric_limits<double>::infinity();
      for (CellIndex c : cluster) {
        const Point2 p = grid.geometry().CellCenter(c);
        const double d = SquaredNorm(p - f.centroid);
        if (d < best) {
          best = d;
          f.target = p;
        }
      }
      result.push_back(f);
    }
  }
  return result;
}

MapAccuracy CompareMaps(const OccupancyGrid& map, const OccupancyGrid& truth) {
  MapAccuracy a;
  long agree = 0;
  long map_free = 0;
  long map_free_true = 0;
  for (int y = 0; y < map.height(); ++y) {
    for (int x = 0; x < map.width(); ++x) {
      const CellState s = map.at(x, y);
      if (s == CellState::kUnknown) continue;
      const CellState t = truth.StateAt(map.geometry().CellCenter({x, y}));
      ++a.known_cells;
      if (s == t) ++agree;
      if (s == CellState::kFree) {
        ++map_free;
        if (t == CellState::kFree) ++map_free_true;
      }
    }
  }
  long truth_free = 0;
  long truth_free_seen = 0;
  for (int y = 0; y < truth.height(); ++y) {
    for (int x = 0; x < truth.width(); ++x) {
      if (truth.at(x, y) != CellState::kFree) continue;
      ++truth_free;
      if (map.StateAt(truth.geometry().CellCenter({x, y})) == CellState::kFree) ++truth_free_seen;
    }
  }
  a.agreement = a.known_cells > 0 ? static_cast<double>(agree) / a.known_cells : 0.0;
  a.free_precision = map_free > 0 ? static_cast<double>(map_free_true) / map_free : 0.0;
  a.free_coverage = truth_free > 0 ? static_cast<double>(truth_free_seen) / truth_free : 0.0;
  return a;
}

std::vector<CellIndex> WeakestBarrier(const GridGeometry& g,
                                      const std::vector<std::uint8_t>& evidence, Point2 start,
                                      Point2 goal, double radius_m, double keep_start_m) {
  FLOORNAV_CHECK(evidence.size() == static_cast<std::size_t>(g.width) * g.height);
  const auto s = g.WorldToCell(start);
  const auto t = g.WorldToCell(goal);
  if (!s || !t || g.width <= 0 || g.height <= 0) return {};
  // The C-space block: the strongest evidence within the growth radius (a disk dilation). The
  // planner blocks a cell when any point of it is that close to any point of an obstacle cell,
  // so centre to centre the reach is up to 1.5 cells longer.
  const int r = std::max(0, static_cast<int>(std::ceil(radius_m / g.resolution_m + 1.5 - 1e-9)));
  const cv::Mat ev(g.height, g.width, CV_8UC1, const_cast<std::uint8_t*>(evidence.data()));
  cv::Mat block;
  cv::dilate(ev, block, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}));
  const auto index = [&](CellIndex c) { return static_cast<std::size_t>(c.y) * g.width + c.x; };
  // A* (8-connected; the straight-line distance is a lower bound of every cost).
  constexpr double kPerEvidence = 1000.0;
  const std::size_t n = evidence.size();
  std::vector<double> cost(n, std::numeric_limits<double>::infinity());
  std::vector<std::int32_t> parent(n, -1);
  using Item = std::pair<double, std::int32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  const auto h = [&](CellIndex c) { return g.resolution_m * std::hypot(c.x - t->x, c.y - t->y); };
  cost[index(*s)] = 0.0;
  open.push({h(*s), static_cast<std::int32_t>(index(*s))});
  bool found = false;
  while (!open.empty()) {
    const auto [f, i] = open.top();
    open.pop();
    const CellIndex c{i % g.width, i / g.width};
    if (f > cost[static_cast<std::size_t>(i)] + h(c) + 1e-9) continue;  // stale
    if (c.x == t->x && c.y == t->y) {
      found = true;
      break;
    }
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const CellIndex d{c.x + dx, c.y + dy};
        if (!g.Contains(d)) continue;
        const std::uint8_t b = block.at<std::uint8_t>(d.y, d.x);
        if (b == 255) continue;  // never forgotten: impassable
        const double step = g.resolution_m * ((dx != 0 && dy != 0) ? std::sqrt(2.0) : 1.0);
        const double next = cost[static_cast<std::size_t>(i)] + step * (1.0 + kPerEvidence * b);
        const std::size_t j = index(d);
        if (next < cost[j]) {
          cost[j] = next;
          parent[j] = i;
          open.push({next + h(d), static_cast<std::int32_t>(j)});
        }
      }
  }
  if (!found) return {};
  // The obstacles within the radius of every blocked path cell.
  std::vector<std::uint8_t> take(n, 0);
  const double keep = radius_m + keep_start_m;
  for (std::int32_t i = static_cast<std::int32_t>(index(*t)); i >= 0;
       i = parent[static_cast<std::size_t>(i)]) {
    const CellIndex c{i % g.width, i / g.width};
    if (block.at<std::uint8_t>(c.y, c.x) == 0) continue;
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx) {
        if (dx * dx + dy * dy > r * r) continue;
        const CellIndex o{c.x + dx, c.y + dy};
        if (!g.Contains(o)) continue;
        const std::size_t k = index(o);
        if (evidence[k] == 0 || evidence[k] == 255) continue;
        if (Distance(g.CellCenter(o), start) < keep) continue;
        take[k] = 1;
      }
  }
  std::vector<CellIndex> cells;
  for (std::size_t k = 0; k < n; ++k)
    if (take[k]) cells.push_back({static_cast<int>(k % g.width), static_cast<int>(k / g.width)});
  return cells;
}

}  // namespace floornav::nav
