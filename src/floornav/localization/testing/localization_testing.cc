#include "floornav/localization/testing/localization_testing.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "floornav/localization/map_matcher.h"

namespace floornav::localization::testing {

using mapping::CellState;
using mapping::GridGeometry;
using mapping::OccupancyGrid;

Expected<std::vector<LaserScan>> ReadCarmenLog(const std::string& path) {
  gzFile file = gzopen(path.c_str(), "rb");
  if (!file) return MakeError(ErrorCode::kNotFound, "{}: cannot open", path);
  std::vector<LaserScan> scans;
  std::string line;
  char buffer[1 << 16];
  int line_no = 0;
  Expected<std::vector<LaserScan>> error;
  bool failed = false;
  auto handle = [&](const std::string& text) {
    ++line_no;
    if (text.rfind("FLASER ", 0) != 0) return;
    std::istringstream in(text.substr(7));
    int n = 0;
    in >> n;
    if (!in || n <= 0 || n > 10000) {
      error = MakeError(ErrorCode::kParse, "{}:{}: bad FLASER beam count", path, line_no);
      failed = true;
      return;
    }
    LaserScan scan;
    scan.ranges_m.resize(n);
    for (double& r : scan.ranges_m) in >> r;
    in >> scan.laser_pose.x >> scan.laser_pose.y >> scan.laser_pose.yaw_rad >> scan.odom_pose.x >>
        scan.odom_pose.y >> scan.odom_pose.yaw_rad >> scan.timestamp_s;
    if (!in) {
      error = MakeError(ErrorCode::kParse, "{}:{}: truncated FLASER line", path, line_no);
      failed = true;
      return;
    }
    scans.push_back(std::move(scan));
  };
  while (!failed) {
    char* got = gzgets(file, buffer, sizeof(buffer));
    if (!got) break;
    line += got;
    if (!line.empty() && line.back() == '\n') {
      line.pop_back();
      handle(line);
      line.clear();
    }
  }
  if (!failed && !line.empty()) handle(line);
  int errnum = 0;
  const char* message = gzerror(file, &errnum);
  const bool read_error = errnum != Z_OK && errnum != Z_STREAM_END;
  const std::string read_message = read_error ? message : "";
  gzclose(file);
  if (failed) return error;
  if (read_error) return MakeError(ErrorCode::kIo, "{}: {}", path, read_message);
  return scans;
}

OccupancyGrid BuildLocalMap(const std::vector<LaserScan>& scans, std::size_t first,
                            std::size_t last, const Pose2& T_world_local, double resolution_m,
                            double max_range_m) {
  last = std::min(last, scans.size());
  const Pose2 T_local_world = Inverse(T_world_local);
  // Bounds of the scan end points in the local frame.
  double min_x = 1e18, min_y = 1e18, max_x = -1e18, max_y = -1e18;
  auto grow = [&](Point2 p) {
    min_x = std::min(min_x, p.x);
    min_y = std::min(min_y, p.y);
    max_x = std::max(max_x, p.x);
    max_y = std::max(max_y, p.y);
  };
  struct Beam {
    Point2 from, to;
    bool hit;
  };
  std::vector<Beam> beams;
  for (std::size_t i = first; i < last; ++i) {
    const LaserScan& s = scans[i];
    const Pose2 T_local_laser = T_local_world * s.laser_pose;
    const int n = static_cast<int>(s.ranges_m.size());
    const Point2 from = T_local_laser.translation();
    grow(from);
    for (int k = 0; k < n; ++k) {
      const double r = s.ranges_m[k];
      if (!(r > 0.05)) continue;
      const bool hit = r < max_range_m;
      const double rr = std::min(r, max_range_m);
      const double a = -kPi / 2 + k * kPi / n;
      const Point2 to = T_local_laser * Point2{rr * std::cos(a), rr * std::sin(a)};
      grow(to);
      beams.push_back({from, to, hit});
    }
  }
  if (beams.empty()) return OccupancyGrid(GridGeometry{0, 0, resolution_m, {}});
  GridGeometry g;
  g.resolution_m = resolution_m;
  g.origin = {std::floor(min_x / resolution_m) * resolution_m - resolution_m,
              std::floor(min_y / resolution_m) * resolution_m - resolution_m};
  g.width = static_cast<int>(std::ceil((max_x - g.origin.x) / resolution_m)) + 2;
  g.height = static_cast<int>(std::ceil((max_y - g.origin.y) / resolution_m)) + 2;
  std::vector<float> logodds(static_cast<std::size_t>(g.width) * g.height, 0.0f);
  auto cell = [&](Point2 p, int& x, int& y) {
    x = static_cast<int>(std::floor((p.x - g.origin.x) / resolution_m));
    y = static_cast<int>(std::floor((p.y - g.origin.y) / resolution_m));
    return x >= 0 && y >= 0 && x < g.width && y < g.height;
  };
  auto add = [&](int x, int y, float v) {
    float& l = logodds[static_cast<std::size_t>(y) * g.width + x];
    l = std::clamp(l + v, -4.0f, 4.0f);
  };
  for (const Beam& b : beams) {
    const double len = Distance(b.from, b.to);
    const int steps = static_cast<int>(len / (0.5 * resolution_m));
    int ex = 0, ey = 0;
    const bool end_in = cell(b.to, ex, ey);
    int px = -1, py = -1;
    for (int k = 0; k < steps; ++k) {
      const Point2 p = b.from + (static_cast<double>(k) / std::max(steps, 1)) * (b.to - b.from);
      int x, y;
      if (!cell(p, x, y)) continue;
      if (x == px && y == py) continue;
      if (b.hit && x == ex && y == ey) break;
      px = x;
      py = y;
      add(x, y, -0.4f);
    }
    if (b.hit && end_in) add(ex, ey, 0.85f);
  }
  OccupancyGrid grid(g);
  auto& cells = grid.mutable_cells();
  for (std::size_t i = 0; i < cells.size(); ++i) {
    cells[i] = logodds[i] > 0.4f    ? CellState::kOccupied
               : logodds[i] < -0.4f ? CellState::kFree
                                    : CellState::kUnknown;
  }
  return grid;
}

OccupancyGrid CutWindow(const OccupancyGrid& global, const Pose2& T_global_local, double size_m) {
  GridGeometry g;
  g.resolution_m = global.resolution_m();
  g.width = g.height = static_cast<int>(std::round(size_m / g.resolution_m));
  g.origin = {-0.5 * g.width * g.resolution_m, -0.5 * g.height * g.resolution_m};
  OccupancyGrid local(g);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      local.set(x, y, global.StateAt(T_global_local * g.CellCenter({x, y})));
    }
  }
  return local;
}

void Degrade(OccupancyGrid& grid, const Degradation& d, std::mt19937& rng) {
  const int w = grid.width(), h = grid.height();
  if (w == 0 || h == 0) return;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> rx(0, w - 1), ry(0, h - 1);
  const double res = grid.resolution_m();
  // Missing wall pieces: pick occupied cells, erase a square around them.
  for (int k = 0, tries = 0; k < d.missing_pieces && tries < 10000; ++tries) {
    const int x = rx(rng), y = ry(rng);
    if (grid.at(x, y) != CellState::kOccupied) continue;
    const int half = static_cast<int>((0.15 + 0.15 * unit(rng)) / res);
    for (int yy = std::max(0, y - half); yy <= std::min(h - 1, y + half); ++yy)
      for (int xx = std::max(0, x - half); xx <= std::min(w - 1, x + half); ++xx)
        grid.set(xx, yy, CellState::kUnknown);
    ++k;
  }
  // Clutter: small occupied blobs in free space.
  for (int k = 0, tries = 0; k < d.clutter_blobs && tries < 10000; ++tries) {
    const int x = rx(rng), y = ry(rng);
    if (grid.at(x, y) != CellState::kFree) continue;
    const int half = static_cast<int>((0.05 + 0.1 * unit(rng)) / res);
    for (int yy = std::max(0, y - half); yy <= std::min(h - 1, y + half); ++yy)
      for (int xx = std::max(0, x - half); xx <= std::min(w - 1, x + half); ++xx)
        grid.set(xx, yy, CellState::kOccupied);
    ++k;
  }
  // Flipped cells.
  for (auto& c : grid.mutable_cells()) {
    if (c == CellState::kUnknown) continue;
    if (unit(rng) < d.flip_fraction) {
      c = c == CellState::kFree ? CellState::kOccupied : CellState::kFree;
    }
  }
}

int CountDistinctCorners(const OccupancyGrid& grid) {
  const LocalizerOptions options;
  const auto segments = Vectorize(grid, options);
  const auto angles = ExtractAngles(segments, options);
  std::vector<Point2> corners;
  for (const Angle& a : angles) {
    const bool square =
        std::abs(a.amplitude_deg - 90) <= 30 || std::abs(a.amplitude_deg - 270) <= 30;
    if (!square) continue;
    if (segments[a.first].length_m() < 0.5 || segments[a.second].length_m() < 0.5) continue;
    bool near = false;
    for (Point2 c : corners) near = near || Distance(c, a.vertex) < 1.0;
    if (!near) corners.push_back(a.vertex);
  }
  return static_cast<int>(corners.size());
}

}  // namespace floornav::localization::testing
