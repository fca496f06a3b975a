#include "floornav/sim/crowd.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <queue>
#include <random>
#include <vector>

#include "floornav/sim/renderer.h"

namespace floornav::sim {

namespace {

constexpr int kMaxCrowd = 1000;

// The floor where a person fits, on a grid of options.resolution_m over the world's bounds,
// and the connected part of it the crowd walks in.
struct CrowdFloor {
  mapping::GridGeometry geo;
  cv::Mat fits;              // CV_8U, 1 where a person's centre may be
  std::vector<int> cells;    // the walking part's cells (index y * width + x)
  std::vector<int> in_part;  // 1 for the walking part's cells

  bool Fits(Point2 p) const {
    const auto c = geo.WorldToCell(p);
    return c && in_part[static_cast<std::size_t>(c->y) * geo.width + c->x] != 0;
  }
  Point2 Center(int index) const { return geo.CellCenter({index % geo.width, index / geo.width}); }
};

// Free cells: free in the world's raster and, in a ROS map world, known free in the map.
cv::Mat FreeCells(const World& world, const mapping::GridGeometry& geo) {
  const mapping::OccupancyGrid raster = RasterizeWorld(world, geo.resolution_m);
  cv::Mat free(geo.height, geo.width, CV_8U, cv::Scalar(0));
  for (int y = 1; y + 1 < geo.height; ++y) {  // the border stays blocked: the bounds are walls
    for (int x = 1; x + 1 < geo.width; ++x) {
      if (raster.at(x, y) != mapping::CellState::kFree) continue;
      if (world.grid_walls &&
          world.grid_walls->grid.StateAt(geo.CellCenter({x, y})) != mapping::CellState::kFree)
        continue;
      free.at<std::uint8_t>(y, x) = 1;
    }
  }
  return free;
}

// The label of the connected part to walk in: the start's, else the largest (0: none).
int WalkingPart(const cv::Mat& labels, int parts, const mapping::GridGeometry& geo, Point2 start) {
  if (const auto c = geo.WorldToCell(start)) {
    const int l = labels.at<int>(c->y, c->x);
    if (l > 0) return l;
  }
  std::vector<int> sizes(static_cast<std::size_t>(parts), 0);
  for (int y = 0; y < labels.rows; ++y)
    for (int x = 0; x < labels.cols; ++x) ++sizes[static_cast<std::size_t>(labels.at<int>(y, x))];
  int best = 0;
  for (int l = 1; l < parts; ++l)
    if (sizes[static_cast<std::size_t>(l)] > (best > 0 ? sizes[static_cast<std::size_t>(best)] : 0))
      best = l;
  return best;
}

CrowdFloor MakeFloor(const World& world, const CrowdOptions& o) {
  CrowdFloor f;
  f.geo.resolution_m = o.resolution_m;
  f.geo.origin = world.bounds_min;
  f.geo.width = std::max(
      1, static_cast<int>(std::ceil((world.bounds_max.x - world.bounds_min.x) / o.resolution_m)));
  f.geo.height = std::max(
      1, static_cast<int>(std::ceil((world.bounds_max.y - world.bounds_min.y) / o.resolution_m)));
  const cv::Mat free = FreeCells(world, f.geo);
  cv::Mat dist;
  cv::distanceTransform(free, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  // A centre is a cell's centre; the nearest blocked cell's edge is half a cell nearer.
  const double need_cells = (o.radius_m + o.clearance_m) / o.resolution_m + 0.5;
  f.fits = cv::Mat(f.geo.height, f.geo.width, CV_8U, cv::Scalar(0));
  for (int y = 0; y < f.geo.height; ++y)
    for (int x = 0; x < f.geo.width; ++x)
      if (dist.at<float>(y, x) >= need_cells) f.fits.at<std::uint8_t>(y, x) = 1;
  cv::Mat labels;
  const int parts = cv::connectedComponents(f.fits, labels, 8, CV_32S);
  const int part = WalkingPart(labels, parts, f.geo, world.start.translation());
  f.in_part.assign(static_cast<std::size_t>(f.geo.width) * f.geo.height, 0);
  if (part == 0) return f;
  for (int y = 0; y < f.geo.height; ++y) {
    for (int x = 0; x < f.geo.width; ++x) {
      if (labels.at<int>(y, x) != part) continue;
      const int i = y * f.geo.width + x;
      f.in_part[static_cast<std::size_t>(i)] = 1;
      f.cells.push_back(i);
    }
  }
  return f;
}

// The shortest 8-connected grid path from cell a to cell b in the walking part (a first);
// empty when there is none.
std::vector<int> GridPath(const CrowdFloor& f, int a, int b) {
  const int W = f.geo.width, H = f.geo.height;
  std::vector<int> parent(static_cast<std::size_t>(W) * H, -1);
  std::queue<int> q;
  parent[static_cast<std::size_t>(a)] = a;
  q.push(a);
  constexpr std::array<std::array<int, 2>, 8> kSteps = {
      {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {1, -1}, {-1, 1}, {-1, -1}}};
  while (!q.empty() && parent[static_cast<std::size_t>(b)] < 0) {
    const int i = q.front();
    q.pop();
    const int x = i % W, y = i / W;
    for (const auto& d : kSteps) {
      const int nx = x + d[0], ny = y + d[1];
      if (nx < 0 || ny < 0 || nx >= W || ny >= H) continue;
      const int n = ny * W + nx;
      if (!f.in_part[static_cast<std::size_t>(n)] || parent[static_cast<std::size_t>(n)] >= 0)
        continue;
      // A diagonal step only between two cells of the part: no corner cut.
      if (d[0] != 0 && d[1] != 0 &&
          (!f.in_part[static_cast<std::size_t>(y * W + nx)] ||
           !f.in_part[static_cast<std::size_t>(ny * W + x)]))
        continue;
      parent[static_cast<std::size_t>(n)] = i;
      q.push(n);
    }
  }
  if (parent[static_cast<std::size_t>(b)] < 0) return {};
  std::vector<int> path{b};
  while (path.back() != a) path.push_back(parent[static_cast<std::size_t>(path.back())]);
  std::reverse(path.begin(), path.end());
  return path;
}

// The straight segment a-b lies in the walking part (sampled every quarter cell).
bool Clear(const CrowdFloor& f, Point2 a, Point2 b) {
  const double step = f.geo.resolution_m / 4;
  const int n = std::max(1, static_cast<int>(std::ceil(Distance(a, b) / step)));
  for (int i = 0; i <= n; ++i)
    if (!f.Fits(a + (static_cast<double>(i) / n) * (b - a))) return false;
  return true;
}

// The grid path as straight legs: from each kept point, the farthest later point in clear
// sight of it. The first point is kept, the last appended.
std::vector<Point2> StraightLegs(const CrowdFloor& f, const std::vector<int>& path) {
  std::vector<Point2> out;
  if (path.empty()) return out;
  std::size_t i = 0;
  out.push_back(f.Center(path[0]));
  while (i + 1 < path.size()) {
    std::size_t j = i + 1;
    while (j + 1 < path.size() && Clear(f, f.Center(path[i]), f.Center(path[j + 1]))) ++j;
    out.push_back(f.Center(path[j]));
    i = j;
  }
  return out;
}

// A random cell of the walking part within [min_leg, max_leg] of `from` (nullopt after tries).
std::optional<int> AnchorNear(const CrowdFloor& f, std::mt19937_64& rng, Point2 from,
                              const CrowdOptions& o) {
  std::uniform_int_distribution<std::size_t> pick(0, f.cells.size() - 1);
  for (int t = 0; t < 400; ++t) {
    const int c = f.cells[pick(rng)];
    const double d = Distance(f.Center(c), from);
    if (d >= o.min_leg_m && d <= o.max_leg_m) return c;
  }
  return std::nullopt;
}

// One closed loop through o.anchors anchors (nullopt when this draw found none).
std::optional<std::vector<Point2>> DrawLoop(const CrowdFloor& f, std::mt19937_64& rng,
                                            const CrowdOptions& o) {
  std::uniform_int_distribution<std::size_t> pick(0, f.cells.size() - 1);
  std::vector<int> anchors{f.cells[pick(rng)]};
  while (static_cast<int>(anchors.size()) < o.anchors) {
    const auto a = AnchorNear(f, rng, f.Center(anchors[0]), o);
    if (!a) return std::nullopt;
    anchors.push_back(*a);
  }
  std::vector<Point2> loop;
  for (std::size_t k = 0; k < anchors.size(); ++k) {
    const std::vector<int> path = GridPath(f, anchors[k], anchors[(k + 1) % anchors.size()]);
    if (path.empty()) return std::nullopt;
    std::vector<Point2> legs = StraightLegs(f, path);
    legs.pop_back();  // the next leg starts there (the last leg ends at the loop's first point)
    loop.insert(loop.end(), legs.begin(), legs.end());
  }
  if (loop.size() < 2) return std::nullopt;
  return loop;
}

double LoopLength(const std::vector<Point2>& w) {
  double total = 0;
  for (std::size_t i = 0; i < w.size(); ++i) total += Distance(w[i], w[(i + 1) % w.size()]);
  return total;
}

// A person on the loop: speed, a start on the loop clear of the robot's start, a colour.
std::optional<Person> PlacePerson(std::vector<Point2> loop, std::mt19937_64& rng,
                                  const CrowdOptions& o, Point2 robot_start) {
  static constexpr std::array<std::array<int, 3>, 5> kClothes = {
      {{60, 70, 140}, {140, 50, 50}, {40, 110, 60}, {170, 150, 60}, {90, 90, 90}}};
  Person p;
  p.waypoints = std::move(loop);
  p.radius_m = o.radius_m;
  p.speed_mps = std::uniform_real_distribution<double>(o.min_speed_mps, o.max_speed_mps)(rng);
  const auto& clothes = kClothes[rng() % kClothes.size()];
  p.material.color_rgb.assign(clothes.begin(), clothes.end());
  std::uniform_real_distribution<double> along(0.0, LoopLength(p.waypoints));
  for (int t = 0; t < 50; ++t) {
    p.start_offset_m = along(rng);
    if (Distance(PersonPositionAt(p, 0.0), robot_start) >= o.start_clearance_m) return p;
  }
  return std::nullopt;
}

}  // namespace

Expected<void> Validate(const CrowdOptions& o) {
  if (o.count < 0 || o.count > kMaxCrowd)
    return MakeError(ErrorCode::kConfig, "count must be 0..{}", kMaxCrowd);
  if (!(o.min_speed_mps > 0) || !(o.max_speed_mps >= o.min_speed_mps) ||
      !std::isfinite(o.max_speed_mps))
    return MakeError(ErrorCode::kConfig, "speeds: need 0 < min_speed_mps <= max_speed_mps");
  if (!(o.radius_m > 0) || !std::isfinite(o.radius_m))
    return MakeError(ErrorCode::kConfig, "radius_m must be positive");
  if (!(o.resolution_m > 0) || !std::isfinite(o.resolution_m))
    return MakeError(ErrorCode::kConfig, "resolution_m must be positive");
  if (!(o.clearance_m >= 0) || !(o.start_clearance_m >= 0))
    return MakeError(ErrorCode::kConfig, "clearance_m and start_clearance_m must be >= 0");
  if (o.anchors < 2) return MakeError(ErrorCode::kConfig, "anchors must be >= 2");
  if (!(o.min_leg_m >= 0) || !(o.max_leg_m >= o.min_leg_m) || !(o.max_leg_m > 0) ||
      !std::isfinite(o.max_leg_m))
    return MakeError(ErrorCode::kConfig, "legs: need 0 <= min_leg_m <= max_leg_m, max positive");
  return {};
}

Expected<void> AddCrowd(World& world, const CrowdOptions& o) {
  if (auto ok = Validate(o); !ok) return tl::unexpected(Annotate(ok.error(), "crowd"));
  if (o.count == 0) return {};
  FillDefaultBounds(world);
  const CrowdFloor floor = MakeFloor(world, o);
  if (floor.cells.empty())
    return MakeError(ErrorCode::kNoPath, "crowd: {} has no floor where a person of {:.2f} m fits",
                     world.name, o.radius_m);
  std::mt19937_64 rng(o.seed);
  std::vector<Person> added;
  for (int attempt = 0; static_cast<int>(added.size()) < o.count; ++attempt) {
    if (attempt >= 20 * o.count + 20)
      return MakeError(ErrorCode::kNoPath,
                       "crowd: {} has too little floor for {} people on loops ({} placed)",
                       world.name, o.count, added.size());
    auto loop = DrawLoop(floor, rng, o);
    if (!loop) continue;
    auto person = PlacePerson(std::move(*loop), rng, o, world.start.translation());
    if (person) added.push_back(std::move(*person));
  }
  world.people.insert(world.people.end(), added.begin(), added.end());
  return {};
}

}  // namespace floornav::sim
