#include "floornav/localization/testing/scan_matching.h"

#include <algorithm>
#include <cmath>

#include "floornav/core/check.h"
#include "floornav/localization/internal/likelihood_field.h"

namespace floornav::localization::testing {
namespace {

constexpr double kFar = 1e6;  // no end point nearby

// The end points of a scan in the laser's frame (BuildLocalMap's beam directions).
std::vector<Point2> EndPoints(const LaserScan& s, double max_range_m) {
  std::vector<Point2> pts;
  const int n = static_cast<int>(s.ranges_m.size());
  for (int k = 0; k < n; ++k) {
    const double r = s.ranges_m[k];
    if (!(r > 0.05) || !(r < max_range_m)) continue;
    const double a = -kPi / 2 + k * kPi / n;
    pts.push_back({r * std::cos(a), r * std::sin(a)});
  }
  return pts;
}

// A distance field over fixed bounds to which end points are added one by one: each cell holds
// its distance to the nearest end point added, exact within `reach` (farther: at least reach).
class EndPointField {
 public:
  EndPointField(Point2 lo, Point2 hi, double resolution_m, double reach_m) : reach_m_(reach_m) {
    auto& g = field_.geometry;
    g.resolution_m = resolution_m;
    g.origin = {std::floor(lo.x / resolution_m) * resolution_m,
                std::floor(lo.y / resolution_m) * resolution_m};
    g.width = static_cast<int>(std::ceil((hi.x - g.origin.x) / resolution_m)) + 1;
    g.height = static_cast<int>(std::ceil((hi.y - g.origin.y) / resolution_m)) + 1;
    field_.distance_m.assign(static_cast<std::size_t>(g.width) * g.height,
                             static_cast<float>(kFar));
  }

  void Add(Point2 p) {
    const auto& g = field_.geometry;
    const double res = g.resolution_m;
    const int r = static_cast<int>(std::ceil(reach_m_ / res)) + 1;
    const int cx = static_cast<int>(std::floor((p.x - g.origin.x) / res));
    const int cy = static_cast<int>(std::floor((p.y - g.origin.y) / res));
    for (int y = std::max(0, cy - r); y <= std::min(g.height - 1, cy + r); ++y) {
      for (int x = std::max(0, cx - r); x <= std::min(g.width - 1, cx + r); ++x) {
        const Point2 c{g.origin.x + (x + 0.5) * res, g.origin.y + (y + 0.5) * res};
        float& d = field_.distance_m[static_cast<std::size_t>(y) * g.width + x];
        d = std::min(d, static_cast<float>(Distance(c, p)));
      }
    }
  }

  const internal::LikelihoodField& field() const { return field_; }

 private:
  internal::LikelihoodField field_;
  double reach_m_;
};

// The best pose within the window around `prediction`: FieldScore less the prior, first on a
// coarse lattice of the window (5 steps per axis), then by pattern search down to 5 mm and
// 0.05 degrees, never leaving the window.
Pose2 MatchInWindow(const internal::LikelihoodField& field, const internal::FieldPoints& points,
                    const Pose2& prediction, const ScanMatchOptions& o) {
  const internal::FieldScoring scoring{o.sigma_m, 0.0, 0.0};
  const double wm = o.window_m, wr = DegToRad(o.window_deg);
  auto inside = [&](const Pose2& T) {
    return std::abs(T.x - prediction.x) <= wm + 1e-12 &&
           std::abs(T.y - prediction.y) <= wm + 1e-12 &&
           std::abs(AngleDifference(T.yaw_rad, prediction.yaw_rad)) <= wr + 1e-12;
  };
  auto score = [&](const Pose2& T) {
    const double dx = (T.x - prediction.x) / wm, dy = (T.y - prediction.y) / wm;
    const double dr = AngleDifference(T.yaw_rad, prediction.yaw_rad) / wr;
    return internal::FieldScore(field, points, T, scoring) -
           o.prior_weight * (dx * dx + dy * dy + dr * dr);
  };
  Pose2 best = prediction;
  double best_score = score(prediction);
  for (int ix = -2; ix <= 2; ++ix) {
    for (int iy = -2; iy <= 2; ++iy) {
      for (int ir = -2; ir <= 2; ++ir) {
        const Pose2 T{prediction.x + 0.5 * wm * ix, prediction.y + 0.5 * wm * iy,
                      NormalizeAngle(prediction.yaw_rad + 0.5 * wr * ir)};
        const double v = score(T);
        if (v > best_score) {
          best_score = v;
          best = T;
        }
      }
    }
  }
  double step_m = 0.25 * wm, step_rad = 0.25 * wr;
  while (step_m >= 0.005 || step_rad >= DegToRad(0.05)) {
    bool moved = false;
    const Pose2 moves[6] = {{step_m, 0, 0},  {-step_m, 0, 0},  {0, step_m, 0},
                            {0, -step_m, 0}, {0, 0, step_rad}, {0, 0, -step_rad}};
    for (const Pose2& m : moves) {
      const Pose2 T{best.x + m.x, best.y + m.y, NormalizeAngle(best.yaw_rad + m.yaw_rad)};
      if (!inside(T)) continue;
      const double v = score(T);
      if (v > best_score) {
        best_score = v;
        best = T;
        moved = true;
      }
    }
    if (!moved) {
      step_m *= 0.5;
      step_rad *= 0.5;
    }
  }
  return best;
}

}  // namespace

std::vector<Pose2> ScanMatchedPoses(const std::vector<LaserScan>& scans, std::size_t first,
                                    std::size_t last, const ScanMatchOptions& o,
                                    double resolution_m, double max_range_m) {
  FLOORNAV_CHECK(o.window_m > 0 && o.window_deg > 0 && o.sigma_m > 0 && resolution_m > 0);
  last = std::min(last, scans.size());
  std::vector<Pose2> poses;
  if (first >= last) return poses;
  // The field's bounds: the odometry's track of the stretch, widened by the sensor's range and
  // by a margin for the refined poses' departures from it.
  const Pose2 T_local_world = Inverse(scans[first].laser_pose);
  Point2 lo{0, 0}, hi{0, 0};
  for (std::size_t i = first; i < last; ++i) {
    const Point2 p = (T_local_world * scans[i].laser_pose).translation();
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
  }
  const double margin = max_range_m + 1.0;
  EndPointField field({lo.x - margin, lo.y - margin}, {hi.x + margin, hi.y + margin}, resolution_m,
                      3 * o.sigma_m);
  for (std::size_t i = first; i < last; ++i) {
    internal::FieldPoints points;
    points.walls = EndPoints(scans[i], max_range_m);
    Pose2 T;  // the first scan is the origin
    if (i > first) {
      const Pose2 increment = Inverse(scans[i - 1].laser_pose) * scans[i].laser_pose;
      T = poses.back() * increment;
      if (static_cast<int>(points.walls.size()) >= o.min_points) {
        T = MatchInWindow(field.field(), points, T, o);
      }
    }
    poses.push_back(T);
    for (Point2 p : points.walls) field.Add(T * p);
  }
  return poses;
}

mapping::OccupancyGrid BuildScanMatchedMap(const std::vector<LaserScan>& scans, std::size_t first,
                                           std::size_t last, const ScanMatchOptions& o,
                                           double resolution_m, double max_range_m) {
  last = std::min(last, scans.size());
  const std::vector<Pose2> poses =
      ScanMatchedPoses(scans, first, last, o, resolution_m, max_range_m);
  std::vector<LaserScan> placed(scans.begin() + static_cast<std::ptrdiff_t>(first),
                                scans.begin() + static_cast<std::ptrdiff_t>(last));
  for (std::size_t k = 0; k < placed.size(); ++k) placed[k].laser_pose = poses[k];
  return BuildLocalMap(placed, 0, placed.size(), Pose2{}, resolution_m, max_range_m);
}

}  // namespace floornav::localization::testing
