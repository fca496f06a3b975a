#include "floornav/nav/grid_tools.h"

#include <algorithm>
#include <cmath>
#include <deque>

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

}  // namespace floornav::nav
