// The likelihood profile's field, points, score and refinement (internal/likelihood_field.h).
#include "floornav/localization/internal/likelihood_field.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <utility>
#include <vector>

namespace floornav::localization::internal {
namespace {

constexpr double kFar = 1e6;  // distance outside the global grid

// Euclidean distance (cells) of every cell to the nearest occupied one; no occupied cell at
// all gives a large distance everywhere.
cv::Mat DistanceCells(const mapping::OccupancyGrid& grid) {
  const int w = grid.width(), h = grid.height();
  cv::Mat not_wall(h, w, CV_8U, cv::Scalar(255));
  bool any = false;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (grid.at(x, y) == mapping::CellState::kOccupied) {
        not_wall.at<std::uint8_t>(y, x) = 0;
        any = true;
      }
    }
  }
  cv::Mat dist;
  if (!any) return cv::Mat(h, w, CV_32F, cv::Scalar(static_cast<float>(kFar)));
  cv::distanceTransform(not_wall, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  return dist;
}

}  // namespace

void Thin(std::vector<Point2>& pts, double spacing) {
  std::vector<std::pair<std::int64_t, Point2>> keyed;
  keyed.reserve(pts.size());
  for (Point2 p : pts) {
    const auto kx = static_cast<std::int64_t>(std::floor(p.x / spacing));
    const auto ky = static_cast<std::int64_t>(std::floor(p.y / spacing));
    keyed.push_back({(kx << 32) ^ (ky & 0xffffffff), p});
  }
  std::stable_sort(keyed.begin(), keyed.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  pts.clear();
  for (std::size_t i = 0; i < keyed.size(); ++i)
    if (i == 0 || keyed[i].first != keyed[i - 1].first) pts.push_back(keyed[i].second);
}

double LikelihoodField::DistanceAt(Point2 p) const {
  const double fx = (p.x - geometry.origin.x) / geometry.resolution_m - 0.5;
  const double fy = (p.y - geometry.origin.y) / geometry.resolution_m - 0.5;
  const int x = static_cast<int>(std::floor(fx)), y = static_cast<int>(std::floor(fy));
  if (x < 0 || y < 0 || x + 1 >= geometry.width || y + 1 >= geometry.height) return kFar;
  const double ax = fx - x, ay = fy - y;
  const std::size_t i = static_cast<std::size_t>(y) * geometry.width + x;
  const std::size_t j = i + static_cast<std::size_t>(geometry.width);
  return (1 - ay) * ((1 - ax) * distance_m[i] + ax * distance_m[i + 1]) +
         ay * ((1 - ax) * distance_m[j] + ax * distance_m[j + 1]);
}

LikelihoodField BuildLikelihoodField(const mapping::OccupancyGrid& global) {
  LikelihoodField f;
  f.geometry = global.geometry();
  const cv::Mat dist = DistanceCells(global);
  f.distance_m.resize(static_cast<std::size_t>(global.width()) * global.height());
  const float res = static_cast<float>(global.resolution_m());
  for (int y = 0; y < global.height(); ++y) {
    const float* row = dist.ptr<float>(y);
    for (int x = 0; x < global.width(); ++x)
      f.distance_m[static_cast<std::size_t>(y) * global.width() + x] =
          std::min(row[x] * res, static_cast<float>(kFar));
  }
  return f;
}

FieldPoints SampleFieldPoints(const mapping::OccupancyGrid& local, double wall_spacing_m,
                              double free_spacing_m, double free_clearance_m) {
  FieldPoints out;
  const cv::Mat dist = DistanceCells(local);
  const double clear_cells = free_clearance_m / local.resolution_m();
  const auto& g = local.geometry();
  for (int y = 0; y < local.height(); ++y) {
    for (int x = 0; x < local.width(); ++x) {
      const mapping::CellState s = local.at(x, y);
      if (s == mapping::CellState::kOccupied) {
        out.walls.push_back(g.CellCenter({x, y}));
      } else if (s == mapping::CellState::kFree && dist.at<float>(y, x) >= clear_cells) {
        out.free.push_back(g.CellCenter({x, y}));
      }
    }
  }
  Thin(out.walls, wall_spacing_m);
  Thin(out.free, free_spacing_m);
  return out;
}

double FieldScore(const LikelihoodField& field, const FieldPoints& points, const Pose2& T,
                  const FieldScoring& s) {
  if (points.walls.empty()) return 0.0;
  const double inv2s2 = 1.0 / (2 * s.sigma_m * s.sigma_m);
  const double reach = 3 * s.sigma_m;
  const double c = std::cos(T.yaw_rad), sn = std::sin(T.yaw_rad);
  auto apply = [&](Point2 p) { return Point2{T.x + c * p.x - sn * p.y, T.y + sn * p.x + c * p.y}; };
  double sum = 0;
  for (Point2 p : points.walls) {
    const double d = field.DistanceAt(apply(p));
    if (d < reach) sum += std::exp(-d * d * inv2s2);
  }
  int on_wall = 0;
  for (Point2 p : points.free) on_wall += field.DistanceAt(apply(p)) < s.on_wall_m;
  return (sum - s.free_cost * on_wall) / static_cast<double>(points.walls.size());
}

Pose2 RefineOnField(const LikelihoodField& field, const FieldPoints& points, Pose2 T,
                    const FieldScoring& scoring) {
  double best = FieldScore(field, points, T, scoring);
  double step_m = 0.1, step_rad = DegToRad(1.0);
  while (step_m >= 0.01) {
    bool moved = false;
    const Pose2 moves[6] = {{step_m, 0, 0},  {-step_m, 0, 0},  {0, step_m, 0},
                            {0, -step_m, 0}, {0, 0, step_rad}, {0, 0, -step_rad}};
    for (const Pose2& m : moves) {
      const Pose2 trial{T.x + m.x, T.y + m.y, NormalizeAngle(T.yaw_rad + m.yaw_rad)};
      const double v = FieldScore(field, points, trial, scoring);
      if (v > best) {
        best = v;
        T = trial;
        moved = true;
      }
    }
    if (!moved) {
      step_m *= 0.5;
      step_rad *= 0.5;
    }
  }
  return T;
}

std::vector<double> WallDirectionHistogram(const mapping::OccupancyGrid& grid, double sigma_deg) {
  const int w = grid.width(), h = grid.height();
  cv::Mat occ(h, w, CV_32F, cv::Scalar(0.0f));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (grid.at(x, y) == mapping::CellState::kOccupied) occ.at<float>(y, x) = 1.0f;
  cv::GaussianBlur(occ, occ, cv::Size(5, 5), 1.0);
  cv::Mat gx, gy;
  cv::Sobel(occ, gx, CV_32F, 1, 0, 3);
  cv::Sobel(occ, gy, CV_32F, 0, 1, 3);
  std::vector<double> hist(360, 0.0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      // Rows grow with y in the grid, so the image gradient is the map-frame gradient.
      const double dx = -gx.at<float>(y, x), dy = -gy.at<float>(y, x);
      const double m = std::hypot(dx, dy);
      if (m < 0.05) continue;
      const int bin = static_cast<int>(std::floor(RadToDeg(std::atan2(dy, dx)) + 180.0)) % 360;
      hist[static_cast<std::size_t>(std::clamp(bin, 0, 359))] += m;
    }
  }
  const double sigma = std::max(0.5, sigma_deg);
  const int reach = static_cast<int>(std::ceil(3 * sigma));
  std::vector<double> smooth(360, 0.0);
  for (int b = 0; b < 360; ++b) {
    if (hist[static_cast<std::size_t>(b)] == 0) continue;
    for (int d = -reach; d <= reach; ++d)
      smooth[static_cast<std::size_t>(((b + d) % 360 + 360) % 360)] +=
          hist[static_cast<std::size_t>(b)] * std::exp(-0.5 * d * d / (sigma * sigma));
  }
  return smooth;
}

std::vector<double> AlignedYaws(const std::vector<double>& local, const std::vector<double>& global,
                                double step_rad, double keep_fraction) {
  const int n = std::max(1, static_cast<int>(std::lround(2 * kPi / step_rad)));
  std::vector<double> corr(static_cast<std::size_t>(n), 0.0);
  double best = 0;
  for (int k = 0; k < n; ++k) {
    const double yaw = -kPi + k * 2 * kPi / n;
    const int shift = static_cast<int>(std::lround(RadToDeg(yaw)));
    double c = 0;
    for (int b = 0; b < 360; ++b) {
      if (local[static_cast<std::size_t>(b)] == 0) continue;
      // A local direction in bin b lands in bin b + yaw.
      c += local[static_cast<std::size_t>(b)] *
           global[static_cast<std::size_t>(((b + shift) % 360 + 360) % 360)];
    }
    corr[static_cast<std::size_t>(k)] = c;
    best = std::max(best, c);
  }
  std::vector<double> yaws;
  for (int k = 0; k < n; ++k)
    if (best <= 0 || corr[static_cast<std::size_t>(k)] >= keep_fraction * best)
      yaws.push_back(NormalizeAngle(-kPi + k * 2 * kPi / n));
  return yaws;
}

FieldSearchGrids BuildFieldSearchGrids(const mapping::OccupancyGrid& global,
                                       const LikelihoodField& field, double cell_m, double sigma_m,
                                       double free_cost, int levels) {
  FieldSearchGrids out;
  const auto& g = global.geometry();
  const int f = std::max(1, static_cast<int>(std::lround(cell_m / g.resolution_m)));
  mapping::GridGeometry& c = out.geometry;
  c.resolution_m = g.resolution_m * f;
  c.origin = g.origin;
  c.width = (g.width + f - 1) / f;
  c.height = (g.height + f - 1) / f;
  const std::size_t n = static_cast<std::size_t>(c.width) * c.height;
  std::vector<std::int8_t> walls(n, 0), free(n, 0);
  std::vector<int> occupied(n, 0);
  const double inv2s2 = 1.0 / (2 * sigma_m * sigma_m);
  const auto free_score = static_cast<std::int8_t>(-std::lround(100.0 * std::min(free_cost, 1.27)));
  int x0 = c.width, x1 = -1, y0 = c.height, y1 = -1;
  const auto& cells = global.cells();
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * g.width + x;
      const int cx = x / f, cy = y / f;
      const std::size_t k = static_cast<std::size_t>(cy) * c.width + cx;
      const double d = field.distance_m[i];
      if (d < 3 * sigma_m)
        walls[k] = std::max(
            walls[k], static_cast<std::int8_t>(std::lround(100.0 * std::exp(-d * d * inv2s2))));
      occupied[k] += cells[i] == mapping::CellState::kOccupied;
      if (cells[i] != mapping::CellState::kUnknown) {
        x0 = std::min(x0, cx);
        x1 = std::max(x1, cx);
        y0 = std::min(y0, cy);
        y1 = std::max(y1, cy);
      }
    }
  }
  for (std::size_t k = 0; k < n; ++k)
    if (4 * occupied[k] >= f * f) free[k] = free_score;
  out.walls = BuildPyramid(std::move(walls), c.width, c.height, std::clamp(levels, 1, 10));
  out.free = BuildPyramid(std::move(free), c.width, c.height, 1);  // only leaves read it
  out.x0 = x0;
  out.x1 = x1;
  out.y0 = y0;
  out.y1 = y1;
  return out;
}

}  // namespace floornav::localization::internal
