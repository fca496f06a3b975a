#include "floornav/nav/wall_heading.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "floornav/core/check.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/nav/internal/options_check.h"

namespace floornav::nav {

namespace {

constexpr double kQuarterTurn = std::numbers::pi / 2;

// The wall axis is defined modulo a quarter turn: walls at right angles share it.
double ModQuarter(double a) { return std::remainder(a, kQuarterTurn); }

// The run of points[first..last]: its total-least-squares line (localization::FitSegment),
// with the points' rms distance from that line.
WallRun FitRun(const std::vector<Point2>& points, int first, int last) {
  const localization::Segment segment = localization::FitSegment(points, first, last);
  WallRun run;
  run.points = last - first + 1;
  run.length_m = segment.length_m();
  if (run.length_m <= 0) return run;
  run.angle_rad = std::remainder(segment.direction_rad(), std::numbers::pi);
  const Point2 u = (segment.end - segment.start) / run.length_m;
  double sq = 0;
  for (int i = first; i <= last; ++i) {
    const double across = Cross(u, points[i] - segment.start);
    sq += across * across;
  }
  run.rms_m = std::sqrt(sq / run.points);
  return run;
}

}  // namespace

Expected<void> Validate(const WallHeadingOptions& o) {
  if (auto ok =
          detail::RequirePositive("wall_heading", {{o.max_point_range_m, "max_point_range_m"},
                                                   {o.max_gap_m, "max_gap_m"},
                                                   {o.split_distance_m, "split_distance_m"},
                                                   {o.min_run_m, "min_run_m"},
                                                   {o.max_run_rms_m, "max_run_rms_m"},
                                                   {o.lock_length_m, "lock_length_m"},
                                                   {o.lock_max_spread_rad, "lock_max_spread_rad"},
                                                   {o.max_deviation_rad, "max_deviation_rad"},
                                                   {o.max_step_rad, "max_step_rad"}});
      !ok)
    return ok;
  if (o.min_run_points < 3)
    return MakeError(ErrorCode::kConfig, "wall_heading.min_run_points must be >= 3");
  if (!(o.lock_window_m >= o.lock_length_m) || !std::isfinite(o.lock_window_m))
    return MakeError(ErrorCode::kConfig, "wall_heading.lock_window_m must be >= lock_length_m");
  if (!(o.max_deviation_rad < std::numbers::pi / 4))
    return MakeError(ErrorCode::kConfig, "wall_heading.max_deviation_rad must be < pi/4");
  if (!(o.lock_min_inlier_fraction > 0.5 && o.lock_min_inlier_fraction <= 1))
    return MakeError(ErrorCode::kConfig,
                     "wall_heading.lock_min_inlier_fraction must lie in (0.5, 1]");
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
    if (IsFinite(p) && SquaredNorm(p) <= max_r2) near.push_back(p);
  // Chains of neighbouring feet, cut at their corners; every piece a candidate run.
  std::vector<WallRun> runs;
  std::size_t chain_start = 0;
  for (std::size_t i = 1; i <= near.size(); ++i) {
    const bool chain_ends = i == near.size() || Distance(near[i], near[i - 1]) > options.max_gap_m;
    if (!chain_ends) continue;
    const std::vector<Point2> chain(near.begin() + static_cast<std::ptrdiff_t>(chain_start),
                                    near.begin() + static_cast<std::ptrdiff_t>(i));
    chain_start = i;
    const std::vector<int> breaks = localization::SplitAndMerge(chain, options.split_distance_m);
    for (std::size_t k = 0; k + 1 < breaks.size(); ++k) {
      if (breaks[k + 1] - breaks[k] + 1 < options.min_run_points) continue;
      const WallRun run = FitRun(chain, breaks[k], breaks[k + 1]);
      if (run.length_m >= options.min_run_m && run.rms_m <= options.max_run_rms_m)
        runs.push_back(run);
    }
  }
  return runs;
}

WallHeading::WallHeading(const WallHeadingOptions& options) : options_(options) {
  FLOORNAV_CHECK_MSG(Validate(options).has_value(), "invalid WallHeadingOptions");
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
      if (options_.lock_on_inliers) {
        const double angle = ModQuarter(T_map_base.yaw_rad + run.angle_rad);
        learnt_.push_back({angle, run.length_m, run.length_m * std::cos(4 * angle),
                           run.length_m * std::sin(4 * angle)});
      }
    }
    if (sum_length_ < options_.lock_length_m) return result;
    const double resultant = std::hypot(sum_cos_, sum_sin_) / sum_length_;
    const double spread = std::sqrt(-2 * std::log(std::max(resultant, 1e-12))) / 4;
    if (spread <= options_.lock_max_spread_rad) {
      axis_ = std::atan2(sum_sin_, sum_cos_) / 4;
    } else if (options_.lock_on_inliers) {
      axis_ = InlierAxis();
    }
    if (axis_ && *axis_ < 0) *axis_ += kQuarterTurn;
    if (axis_) learnt_ = {};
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

std::optional<double> WallHeading::InlierAxis() const {
  // Every learnt run's angle is a candidate; its inliers lie within lock_max_spread_rad. The
  // axis is the best candidate's inliers' length-weighted mean direction (of 4 * angle: a
  // quarter turn is a full one).
  const double window = options_.lock_max_spread_rad;
  double best_length = 0.0, best_cos = 0.0, best_sin = 0.0;
  for (const LearntRun& candidate : learnt_) {
    double length = 0.0, c = 0.0, s = 0.0;
    for (const LearntRun& r : learnt_) {
      if (std::abs(ModQuarter(r.angle_rad - candidate.angle_rad)) > window) continue;
      length += r.length_m;
      c += r.weighted_cos4;
      s += r.weighted_sin4;
    }
    if (length > best_length) {
      best_length = length;
      best_cos = c;
      best_sin = s;
    }
  }
  if (best_length < options_.lock_length_m ||
      best_length < options_.lock_min_inlier_fraction * sum_length_)
    return std::nullopt;
  return std::atan2(best_sin, best_cos) / 4;
}

}  // namespace floornav::nav
