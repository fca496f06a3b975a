#include "floornav/nav/wall_heading.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "floornav/core/check.h"

namespace floornav::nav {

namespace {

constexpr double kQuarterTurn = std::numbers::pi / 2;

// The wall axis is defined modulo a quarter turn: walls at right angles share it.
double ModQuarter(double a) { return std::remainder(a, kQuarterTurn); }

// Distance of p from the line through a and b (a != b).
double DistanceToChord(const Point2& p, const Point2& a, const Point2& b) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double len = std::hypot(dx, dy);
  if (len < 1e-9) return std::hypot(p.x - a.x, p.y - a.y);
  return std::abs(dx * (p.y - a.y) - dy * (p.x - a.x)) / len;
}

// Splits points[first..last] (inclusive) at the point farthest from the chord while it is
// farther than split_distance_m; appends the resulting [first, last] index pairs.
void SplitAtCorners(const std::vector<Point2>& points, std::size_t first, std::size_t last,
                    double split_distance_m,
                    std::vector<std::pair<std::size_t, std::size_t>>& out) {
  double worst = 0.0;
  std::size_t worst_i = first;
  for (std::size_t i = first + 1; i < last; ++i) {
    const double d = DistanceToChord(points[i], points[first], points[last]);
    if (d > worst) {
      worst = d;
      worst_i = i;
    }
  }
  if (worst > split_distance_m) {
    SplitAtCorners(points, first, worst_i, split_distance_m, out);
    SplitAtCorners(points, worst_i, last, split_distance_m, out);
  } else {
    out.emplace_back(first, last);
  }
}

// Total-least-squares line of points[first..last].
WallRun FitRun(const std::vector<Point2>& points, std::size_t first, std::size_t last) {
  const double n = static_cast<double>(last - first + 1);
  double mx = 0, my = 0;
  for (std::size_t i = first; i <= last; ++i) {
    mx += points[i].x;
    my += points[i].y;
  }
  mx /= n;
  my /= n;
  double sxx = 0, syy = 0, sxy = 0;
  for (std::size_t i = first; i <= last; ++i) {
    const double dx = points[i].x - mx, dy = points[i].y - my;
    sxx += dx * dx;
    syy += dy * dy;
    sxy += dx * dy;
  }
  WallRun run;
  const double angle = 0.5 * std::atan2(2 * sxy, sxx - syy);  // the principal direction
  run.angle_rad = std::remainder(angle, std::numbers::pi);
  const double c = std::cos(angle), s = std::sin(angle);
  double lo = 1e9, hi = -1e9, sq = 0;
  for (std::size_t i = first; i <= last; ++i) {
    const double dx = points[i].x - mx, dy = points[i].y - my;
    const double along = c * dx + s * dy, across = -s * dx + c * dy;
    lo = std::min(lo, along);
    hi = std::max(hi, along);
    sq += across * across;
  }
  run.length_m = hi - lo;
  run.points = static_cast<int>(n);
  run.rms_m = std::sqrt(sq / n);
  return run;
}

}  // namespace

Expected<void> Validate(const WallHeadingOptions& o) {
  for (auto [v, name] : {std::pair{o.max_point_range_m, "max_point_range_m"},
                         {o.max_gap_m, "max_gap_m"},
                         {o.split_distance_m, "split_distance_m"},
                         {o.min_run_m, "min_run_m"},
                         {o.max_run_rms_m, "max_run_rms_m"},
                         {o.lock_length_m, "lock_length_m"},
                         {o.lock_max_spread_rad, "lock_max_spread_rad"},
                         {o.max_deviation_rad, "max_deviation_rad"},
                         {o.max_step_rad, "max_step_rad"}}) {
    if (!(v > 0) || !std::isfinite(v))
      return MakeError(ErrorCode::kConfig, "wall_heading.{} must be > 0", name);
  }
  if (o.min_run_points < 3)
    return MakeError(ErrorCode::kConfig, "wall_heading.min_run_points must be >= 3");
  if (!(o.lock_window_m >= o.lock_length_m) || !std::isfinite(o.lock_window_m))
    return MakeError(ErrorCode::kConfig, "wall_heading.lock_window_m must be >= lock_length_m");
  if (!(o.max_deviation_rad < std::numbers::pi / 4))
    return MakeError(ErrorCode::kConfig, "wall_heading.max_deviation_rad must be < pi/4");
  if (!(o.gain > 0 && o.gain <= 1))
    return MakeError(ErrorCode::kConfig, "wall_heading.gain must lie in (0, 1]");
  return {};
}

std::vector<WallRun> FindWallRuns(const std::vector<Point2>& points,
                                  const WallHeadingOptions& options) {
  std::vector<Point2> near;
  near.reserve(points.size());
  const double max_r2 = options.max_point_range_m * options.max_point_range_m;
  for (const Point2& p : points)
    if (std::isfinite(p.x) && std::isfinite(p.y) && p.x * p.x + p.y * p.y <= max_r2)
      near.push_back(p);
  std::vector<std::pair<std::size_t, std::size_t>> pieces;
  std::size_t chain_start = 0;
  for (std::size_t i = 1; i <= near.size(); ++i) {
    const bool chain_ends =
        i == near.size() ||
        std::hypot(near[i].x - near[i - 1].x, near[i].y - near[i - 1].y) > options.max_gap_m;
    if (!chain_ends) continue;
    if (i - chain_start >= 2)
      SplitAtCorners(near, chain_start, i - 1, options.split_distance_m, pieces);
    chain_start = i;
  }
  std::vector<WallRun> runs;
  for (const auto& [first, last] : pieces) {
    if (static_cast<int>(last - first + 1) < options.min_run_points) continue;
    const WallRun run = FitRun(near, first, last);
    if (run.length_m >= options.min_run_m && run.rms_m <= options.max_run_rms_m)
      runs.push_back(run);
  }
  return runs;
}

WallHeading::WallHeading(const WallHeadingOptions& options) : options_(options) {
  FLOORNAV_CHECK_MSG(Validate(options).has_value(), "invalid WallHeadingOptions");
}

void WallHeading::Reset() {
  axis_.reset();
  sum_cos_ = sum_sin_ = sum_length_ = 0.0;
}

WallHeadingResult WallHeading::Observe(const std::vector<Point2>& points_base,
                                       const Pose2& T_map_base) {
  WallHeadingResult result;
  if (!options_.enabled || !std::isfinite(T_map_base.yaw_rad)) return result;
  const std::vector<WallRun> runs = FindWallRuns(points_base, options_);
  result.runs = static_cast<int>(runs.size());
  if (!axis_) {
    // Learning: 4 * angle makes walls at right angles (and opposite directions) agree.
    if (sum_length_ >= options_.lock_window_m) return result;  // no common axis: gave up
    for (const WallRun& run : runs) {
      const double a = 4 * (T_map_base.yaw_rad + run.angle_rad);
      sum_cos_ += run.length_m * std::cos(a);
      sum_sin_ += run.length_m * std::sin(a);
      sum_length_ += run.length_m;
    }
    if (sum_length_ < options_.lock_length_m) return result;
    const double resultant = std::hypot(sum_cos_, sum_sin_) / sum_length_;
    const double spread = std::sqrt(-2 * std::log(std::max(resultant, 1e-12))) / 4;
    if (spread <= options_.lock_max_spread_rad) {
      double axis = std::atan2(sum_sin_, sum_cos_) / 4;
      if (axis < 0) axis += kQuarterTurn;
      axis_ = axis;
    }
    result.locked = axis_.has_value();
    return result;
  }
  result.locked = true;
  double sum_w = 0.0, sum_wd = 0.0;
  for (const WallRun& run : runs) {
    const double deviation = ModQuarter(T_map_base.yaw_rad + run.angle_rad - *axis_);
    if (std::abs(deviation) > options_.max_deviation_rad) continue;
    ++result.used;
    sum_w += run.length_m;
    sum_wd += run.length_m * deviation;
  }
  if (result.used == 0) return result;
  result.error_rad = sum_wd / sum_w;
  result.correction_rad =
      -std::clamp(options_.gain * result.error_rad, -options_.max_step_rad, options_.max_step_rad);
  return result;
}

}  // namespace floornav::nav
