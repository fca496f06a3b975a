#include "floornav/nav/view_choice.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <set>
#include <utility>

namespace floornav::nav {

using mapping::CellIndex;
using mapping::CellState;

ViewFootprint CameraFootprint(const camera::FloorCamera& camera, double min_range_m,
                              double max_range_m, double ray_step_rad, double step_m) {
  ViewFootprint fp;
  fp.ray_step_rad = ray_step_rad;
  const auto in_image = [&](Point2 p_base) {
    const auto px = camera::BaseToPixel(camera, p_base);
    return px && px->x >= 0 && px->y >= 0 && px->x <= camera.width_px - 1 &&
           px->y <= camera.height_px - 1;
  };
  const int half = static_cast<int>(std::ceil(kPi / ray_step_rad));
  for (int k = -half; k <= half; ++k) {
    const double a = k * ray_step_rad;
    const Point2 dir{std::cos(a), std::sin(a)};
    double near = -1.0, far = -1.0;
    for (double r = std::max(min_range_m, step_m); r <= max_range_m + 1e-9; r += step_m) {
      if (!in_image(r * dir)) continue;
      if (near < 0) near = r;
      far = r;
    }
    if (near < 0) continue;
    fp.rays.push_back({a, near, far});
    fp.far_m = std::max(fp.far_m, far);
  }
  return fp;
}

double DistanceField::At(Point2 p) const {
  const CellIndex c = geometry.CellAt(p);
  if (!geometry.Contains(c)) return kUnreached;
  return metres[static_cast<std::size_t>(c.y) * geometry.width + c.x];
}

DistanceField ComputeDistanceField(const mapping::GridGeometry& g,
                                   const std::vector<std::uint8_t>& passable, Point2 start) {
  DistanceField field;
  field.geometry = g;
  field.metres.assign(static_cast<std::size_t>(g.width) * g.height,
                      std::numeric_limits<float>::infinity());
  const CellIndex s = g.CellAt(start);
  if (!g.Contains(s)) return field;
  using Item = std::pair<float, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  const int s_index = s.y * g.width + s.x;
  field.metres[s_index] = 0.0f;
  open.push({0.0f, s_index});
  const float straight = static_cast<float>(g.resolution_m);
  const float diagonal = static_cast<float>(g.resolution_m * std::sqrt(2.0));
  while (!open.empty()) {
    const auto [d, i] = open.top();
    open.pop();
    if (d > field.metres[i]) continue;
    const int x = i % g.width, y = i / g.width;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const int nx = x + dx, ny = y + dy;
        if (nx < 0 || ny < 0 || nx >= g.width || ny >= g.height) continue;
        const int n = ny * g.width + nx;
        if (!passable[n]) continue;
        const float nd = d + (dx != 0 && dy != 0 ? diagonal : straight);
        if (nd < field.metres[n]) {
          field.metres[n] = nd;
          open.push({nd, n});
        }
      }
  }
  return field;
}

ViewCounter::ViewCounter(const mapping::OccupancyGrid& map, const ViewFootprint& footprint,
                         const std::vector<std::uint8_t>& ignored,
                         std::function<bool(Point2)> ignored_outside)
    : map_(map),
      footprint_(footprint),
      ignored_(ignored),
      ignored_outside_(std::move(ignored_outside)),
      step_m_(0.5 * map.resolution_m()) {}

void ViewCounter::CastRay(Point2 origin, double angle, std::vector<double>& cumulative) const {
  const auto& g = map_.geometry();
  const int n = static_cast<int>(std::ceil(footprint_.far_m / step_m_));
  cumulative.assign(n + 1, 0.0);
  const Point2 dir{std::cos(angle), std::sin(angle)};
  const double weight = footprint_.ray_step_rad * step_m_;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double r = (i + 0.5) * step_m_;
    const Point2 p = origin + r * dir;
    const CellIndex c = g.CellAt(p);
    if (g.Contains(c)) {
      const std::size_t index = CellOffset(map_.geometry(), c);
      const CellState s = map_.cells()[index];
      if (s == CellState::kOccupied) {
        std::fill(cumulative.begin() + i + 1, cumulative.end(), sum);
        return;
      }
      if (s == CellState::kUnknown && (ignored_.empty() || !ignored_[index])) sum += r * weight;
    } else if (!ignored_outside_ || !ignored_outside_(p)) {
      sum += r * weight;
    }
    cumulative[i + 1] = sum;
  }
}

namespace {

// The samples [first, last] of a ray (sample i at (i + 0.5) * step) within [near, far].
std::pair<int, int> SampleRange(const ViewFootprint::Ray& ray, double step, int samples) {
  const int first = std::max(0, static_cast<int>(std::ceil(ray.near_m / step - 0.5)));
  const int last = std::min(samples - 1, static_cast<int>(std::floor(ray.far_m / step - 0.5)));
  return {first, last};
}

}  // namespace

double ViewCounter::UnknownArea(const Pose2& pose) const {
  std::vector<double> cumulative;
  double area = 0.0;
  for (const auto& ray : footprint_.rays) {
    CastRay(pose.translation(), pose.yaw_rad + ray.angle_rad, cumulative);
    const auto [first, last] = SampleRange(ray, step_m_, static_cast<int>(cumulative.size()) - 1);
    if (last >= first) area += cumulative[last + 1] - cumulative[first];
  }
  return area;
}

std::vector<double> ViewCounter::UnknownAreaAllRound(Point2 position, int headings) const {
  const double step = footprint_.ray_step_rad;
  const int n = std::max(1, static_cast<int>(std::lround(2 * kPi / step)));
  std::vector<std::vector<double>> fan(n);
  for (int j = 0; j < n; ++j) CastRay(position, j * 2 * kPi / n, fan[j]);
  std::vector<double> areas(headings, 0.0);
  for (int k = 0; k < headings; ++k) {
    const double heading = 2 * kPi * k / headings;
    for (const auto& ray : footprint_.rays) {
      const double a = (heading + ray.angle_rad) / (2 * kPi / n);
      const int j = ((static_cast<int>(std::lround(a)) % n) + n) % n;
      const auto [first, last] = SampleRange(ray, step_m_, static_cast<int>(fan[j].size()) - 1);
      if (last >= first) areas[k] += fan[j][last + 1] - fan[j][first];
    }
  }
  return areas;
}

std::vector<Point2> ViewCounter::UnknownCells(const Pose2& pose) const {
  const auto& g = map_.geometry();
  std::set<std::pair<int, int>> seen;
  std::vector<Point2> cells;
  for (const auto& ray : footprint_.rays) {
    const Point2 dir{std::cos(pose.yaw_rad + ray.angle_rad),
                     std::sin(pose.yaw_rad + ray.angle_rad)};
    for (double r = 0.5 * step_m_; r <= ray.far_m; r += step_m_) {
      const Point2 p = pose.translation() + r * dir;
      const CellIndex c = g.CellAt(p);
      const bool inside = g.Contains(c);
      if (inside && map_.cells()[CellOffset(map_.geometry(), c)] == CellState::kOccupied) break;
      if (r < ray.near_m ||
          (inside && map_.cells()[CellOffset(map_.geometry(), c)] != CellState::kUnknown))
        continue;
      if (seen.insert({c.x, c.y}).second) cells.push_back(g.CellCenter(c));
    }
  }
  return cells;
}

}  // namespace floornav::nav
