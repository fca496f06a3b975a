#include "floornav/localization/map_matcher.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "floornav/localization/internal/correlative.h"
#include "floornav/localization/internal/likelihood_field.h"
#include "floornav/localization/internal/match_steps.h"
#include "floornav/localization/internal/wall_mask.h"

namespace floornav::localization {
// Local points of the correlative search: the wall surface (occupied cells next to free ones)
// and free cells away from the walls, thinned to one per bin, relative to the walls' centroid.
MapMatcher::CorrelativePoints MapMatcher::CorrelativeLocalPoints(
    const mapping::OccupancyGrid& local, const std::vector<Segment>& segments) const {
  const LocalizerOptions& o = options_;
  CorrelativePoints out;
  const auto& g = local.geometry();
  const int w = g.width, h = g.height;
  const auto& cells = local.cells();
  auto at = [&](int x, int y) {
    if (x < 0 || y < 0 || x >= w || y >= h) return mapping::CellState::kUnknown;
    return cells[static_cast<std::size_t>(y) * w + x];
  };
  std::vector<std::uint8_t> occupied(cells.size(), 0);
  for (std::size_t i = 0; i < cells.size(); ++i)
    occupied[i] = cells[i] == mapping::CellState::kOccupied;
  const std::vector<std::uint8_t> dist = internal::ChamferDistance(occupied, w, h);
  const double free_clear = o.correlative_free_clearance_m / local.resolution_m() * 3.0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const mapping::CellState c = at(x, y);
      if (c == mapping::CellState::kOccupied) {
        if (o.correlative_wall_points_from_segments) continue;
        if (at(x + 1, y) == mapping::CellState::kFree ||
            at(x - 1, y) == mapping::CellState::kFree ||
            at(x, y + 1) == mapping::CellState::kFree || at(x, y - 1) == mapping::CellState::kFree)
          out.walls.push_back(g.CellCenter({x, y}));
      } else if (c == mapping::CellState::kFree && o.correlative_see_through_penalty > 0 &&
                 dist[static_cast<std::size_t>(y) * w + x] >= free_clear) {
        out.free.push_back(g.CellCenter({x, y}));
      }
    }
  }
  if (o.correlative_wall_points_from_segments) {
    // Along the wall segments (isolated noise cells never make a segment).
    for (const Segment& sg : segments) {
      const int n =
          std::max(1, static_cast<int>(std::lround(sg.length_m() / o.correlative_point_spacing_m)));
      for (int k = 0; k <= n; ++k)
        out.walls.push_back(sg.start + (static_cast<double>(k) / n) * (sg.end - sg.start));
    }
  }
  internal::Thin(out.walls, o.correlative_point_spacing_m);
  internal::Thin(out.free, o.correlative_free_spacing_m);
  for (Point2 p : out.walls) out.centre += p;
  if (!out.walls.empty()) out.centre = out.centre / static_cast<double>(out.walls.size());
  for (Point2& p : out.walls) p = p - out.centre;
  for (Point2& p : out.free) p = p - out.centre;
  return out;
}

// Length-weighted histogram of the global walls' directions (1 degree bins from -180),
// smoothed by a Gaussian of correlative_yaw_filter_sigma_deg.
const std::vector<double>& MapMatcher::GlobalDirectionHistogram() const {
  std::call_once(corr_->histogram_once, [this] {
    std::vector<double> h(360, 0.0);
    for (const Segment& sg : segments_) {
      const int bin =
          static_cast<int>(std::floor(RadToDeg(NormalizeAngle(sg.direction_rad())) + 180.0)) % 360;
      h[static_cast<std::size_t>(std::max(0, bin))] += sg.length_m();
    }
    const double sigma = std::max(0.5, options_.correlative_yaw_filter_sigma_deg);
    const int reach = static_cast<int>(std::ceil(3 * sigma));
    std::vector<double> smooth(360, 0.0);
    for (int b = 0; b < 360; ++b) {
      if (h[static_cast<std::size_t>(b)] == 0) continue;
      for (int d = -reach; d <= reach; ++d) {
        smooth[static_cast<std::size_t>(((b + d) % 360 + 360) % 360)] +=
            h[static_cast<std::size_t>(b)] * std::exp(-0.5 * d * d / (sigma * sigma));
      }
    }
    corr_->histogram = std::move(smooth);
  });
  return corr_->histogram;
}

// Built on first use (most matches of large local maps never need them).
const MapMatcher::CorrelativeGrids& MapMatcher::Pyramids() const {
  std::call_once(corr_->once, [this] {
    const LocalizerOptions& o = options_;
    CorrelativeGrids& c = corr_->grids;
    const auto& g = global_geometry_;
    const std::size_t n = global_cells_.size();
    std::vector<std::int8_t> walls(n, 0), free(n, 0);
    const double third_m = resolution_m_ / 3.0;
    const double inv2s2 = 1.0 / (2 * o.correlative_sigma_m * o.correlative_sigma_m);
    int x0 = g.width, x1 = -1, y0 = g.height, y1 = -1;
    for (std::size_t i = 0; i < n; ++i) {
      const double d = wall_distance_[i] * third_m;
      if (d <= 0.3) {
        walls[i] = static_cast<std::int8_t>(std::lround(100.0 * std::exp(-d * d * inv2s2)));
      } else if (global_cells_[i] == mapping::CellState::kFree) {
        walls[i] = static_cast<std::int8_t>(-std::lround(100.0 * o.correlative_free_penalty));
      } else if (global_cells_[i] == mapping::CellState::kUnknown) {
        walls[i] = static_cast<std::int8_t>(std::lround(100.0 * o.correlative_unknown_score));
      }
      if (d <= o.correlative_see_through_reach_m + 1e-9)
        free[i] = static_cast<std::int8_t>(-std::lround(100.0 * o.correlative_see_through_penalty));
      else if (global_cells_[i] == mapping::CellState::kUnknown)
        free[i] = static_cast<std::int8_t>(std::lround(100.0 * o.correlative_free_unknown_score));
      if (global_cells_[i] != mapping::CellState::kUnknown) {
        const int x = static_cast<int>(i % static_cast<std::size_t>(g.width));
        const int y = static_cast<int>(i / static_cast<std::size_t>(g.width));
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
      }
    }
    const int levels = std::clamp(o.correlative_levels, 1, 8);
    c.walls = internal::BuildPyramid(std::move(walls), g.width, g.height, levels);
    c.free = internal::BuildPyramid(std::move(free), g.width, g.height, levels);
    const int margin = static_cast<int>(std::lround(0.5 / resolution_m_));
    c.x0 = x0 - margin;
    c.x1 = x1 + margin;
    c.y0 = y0 - margin;
    c.y1 = y1 + margin;
  });
  return corr_->grids;
}

const char* ToString(LocalizationResult::Status status) {
  switch (status) {
    case LocalizationResult::kLocalized:
      return "localized";
    case LocalizationResult::kAmbiguous:
      return "ambiguous";
    case LocalizationResult::kNotLocalized:
      return "not_localized";
  }
  return "not_localized";
}

Expected<void> Validate(const LocalizerOptions& o) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (!positive(o.fit_tolerance_m))
    return MakeError(ErrorCode::kConfig, "fit_tolerance_m must be > 0");
  if (!(o.min_segment_length_m >= 0))
    return MakeError(ErrorCode::kConfig, "min_segment_length_m must be >= 0");
  if (!positive(o.join_distance_m))
    return MakeError(ErrorCode::kConfig, "join_distance_m must be > 0");
  if (!positive(o.vote_height) || !positive(o.amplitude_scale_deg))
    return MakeError(ErrorCode::kConfig, "vote_height and amplitude_scale_deg must be > 0");
  if (!positive(o.sigma_xy_m) || !positive(o.sigma_theta_deg))
    return MakeError(ErrorCode::kConfig, "sigma_xy_m and sigma_theta_deg must be > 0");
  if (o.top_candidates < 1) return MakeError(ErrorCode::kConfig, "top_candidates must be >= 1");
  if (o.prescreen_hypotheses < 0)
    return MakeError(ErrorCode::kConfig, "prescreen_hypotheses must be >= 0");
  if (!positive(o.segment_angle_threshold_deg) || !positive(o.segment_max_distance_m))
    return MakeError(ErrorCode::kConfig, "segment thresholds must be > 0");
  if (!positive(o.K) || !positive(o.K1_deg) || !positive(o.K2_m))
    return MakeError(ErrorCode::kConfig, "K, K1_deg and K2_m must be > 0");
  if (o.refine_iterations < 0)
    return MakeError(ErrorCode::kConfig, "refine_iterations must be >= 0");
  if (!(o.ambiguity_margin >= 0 && o.ambiguity_margin <= 1))
    return MakeError(ErrorCode::kConfig, "ambiguity_margin must be in [0, 1]");
  if (!(o.min_matched_fraction >= 0 && o.min_matched_fraction <= 1))
    return MakeError(ErrorCode::kConfig, "min_matched_fraction must be in [0, 1]");
  if (!(o.min_agreement >= 0 && o.min_agreement <= 1))
    return MakeError(ErrorCode::kConfig, "min_agreement must be in [0, 1]");
  if (o.correlative_below_angles < 0)
    return MakeError(ErrorCode::kConfig, "correlative_below_angles must be >= 0");
  if (!positive(o.correlative_yaw_step_deg) || o.correlative_yaw_step_deg > 45)
    return MakeError(ErrorCode::kConfig, "correlative_yaw_step_deg must be in (0, 45]");
  if (!positive(o.correlative_sigma_m) || !positive(o.correlative_point_spacing_m) ||
      !positive(o.correlative_free_spacing_m))
    return MakeError(ErrorCode::kConfig,
                     "correlative_sigma_m and the correlative spacings must be > 0");
  if (!(o.correlative_free_penalty >= 0 && o.correlative_free_penalty <= 1.27) ||
      !(o.correlative_see_through_penalty >= 0 && o.correlative_see_through_penalty <= 1.27))
    return MakeError(ErrorCode::kConfig, "correlative penalties must be in [0, 1.27]");
  if (!(std::abs(o.correlative_unknown_score) <= 1.27) ||
      !(std::abs(o.correlative_free_unknown_score) <= 1.27))
    return MakeError(ErrorCode::kConfig, "correlative unknown scores must be in [-1.27, 1.27]");
  if (!(o.correlative_free_clearance_m >= 0) || !std::isfinite(o.correlative_free_clearance_m))
    return MakeError(ErrorCode::kConfig, "correlative_free_clearance_m must be >= 0");
  if (!(o.correlative_min_score > 0 && o.correlative_min_score <= 1))
    return MakeError(ErrorCode::kConfig, "correlative_min_score must be in (0, 1]");
  if (o.correlative_keep < 2) return MakeError(ErrorCode::kConfig, "correlative_keep must be >= 2");
  if (o.correlative_levels < 1 || o.correlative_levels > 8)
    return MakeError(ErrorCode::kConfig, "correlative_levels must be in [1, 8]");
  if (o.profile != "paper" && o.profile != "likelihood")
    return MakeError(ErrorCode::kConfig, "profile must be \"likelihood\" or \"paper\", got \"{}\"",
                     o.profile);
  if (!positive(o.field_sigma_m) || !positive(o.field_search_sigma_m) ||
      !positive(o.field_wall_spacing_m) || !positive(o.field_free_spacing_m) ||
      !positive(o.field_search_spacing_m) || !positive(o.field_search_cell_m) ||
      !(o.field_free_clearance_m >= 0))
    return MakeError(ErrorCode::kConfig, "field sigmas and spacings must be > 0");
  if (!(o.field_yaw_filter >= 0 && o.field_yaw_filter <= 1))
    return MakeError(ErrorCode::kConfig, "field_yaw_filter must be in [0, 1]");
  if (!(o.field_search_slack > 0 && o.field_search_slack <= 1))
    return MakeError(ErrorCode::kConfig, "field_search_slack must be in (0, 1]");
  if (!(o.field_free_cost >= 0 && o.field_free_cost <= 1.27))
    return MakeError(ErrorCode::kConfig, "field_free_cost must be in [0, 1.27]");
  if (!positive(o.field_search_yaw_step_deg) || o.field_search_yaw_step_deg > 45)
    return MakeError(ErrorCode::kConfig, "field_search_yaw_step_deg must be in (0, 45]");
  if (o.field_search_levels < 1 || o.field_search_levels > 10 || o.field_search_keep < 2 ||
      o.field_angle_candidates < 0)
    return MakeError(ErrorCode::kConfig,
                     "field_search_levels must be in [1, 10], field_search_keep >= 2, "
                     "field_angle_candidates >= 0");
  if (!(o.field_min_score > 0 && o.field_min_score <= 1) ||
      !(o.field_margin >= 0 && o.field_margin <= 1))
    return MakeError(ErrorCode::kConfig,
                     "field_min_score must be in (0, 1], field_margin in [0, 1]");
  if (!(o.max_resolution_ratio >= 1))
    return MakeError(ErrorCode::kConfig, "max_resolution_ratio must be >= 1");
  return {};
}

MapMatcher::MapMatcher(const mapping::OccupancyGrid& global, LocalizerOptions options)
    : options_(options),
      resolution_m_(global.resolution_m()),
      corr_(std::make_shared<CorrelativeState>()),
      field_(MakeFieldState()) {
  segments_ = Vectorize(global, options_);
  angles_ = ExtractAngles(segments_, options_);
  global_geometry_ = global.geometry();
  global_cells_ = global.cells();
  wall_distance_ = internal::ChamferDistance(
      internal::WallMask(global, internal::WallReachCells(options_.wall_reach_m, resolution_m_)),
      global.width(), global.height());
  // Spatial index: every global segment in each cell its (padded) bounding box touches.
  if (segments_.empty()) return;
  double min_x = std::numeric_limits<double>::max(), min_y = min_x;
  double max_x = std::numeric_limits<double>::lowest(), max_y = max_x;
  for (const Segment& s : segments_) {
    min_x = std::min({min_x, s.start.x, s.end.x});
    min_y = std::min({min_y, s.start.y, s.end.y});
    max_x = std::max({max_x, s.start.x, s.end.x});
    max_y = std::max({max_y, s.start.y, s.end.y});
  }
  const double pad = options_.segment_max_distance_m;
  index_cell_m_ = 1.0;
  index_origin_ = {min_x - pad, min_y - pad};
  index_width_ = static_cast<int>((max_x - min_x + 2 * pad) / index_cell_m_) + 1;
  index_height_ = static_cast<int>((max_y - min_y + 2 * pad) / index_cell_m_) + 1;
  index_.assign(static_cast<std::size_t>(index_width_) * index_height_, {});
  for (int i = 0; i < static_cast<int>(segments_.size()); ++i) {
    const Segment& s = segments_[i];
    const int x0 =
        static_cast<int>((std::min(s.start.x, s.end.x) - pad - index_origin_.x) / index_cell_m_);
    const int x1 =
        static_cast<int>((std::max(s.start.x, s.end.x) + pad - index_origin_.x) / index_cell_m_);
    const int y0 =
        static_cast<int>((std::min(s.start.y, s.end.y) - pad - index_origin_.y) / index_cell_m_);
    const int y1 =
        static_cast<int>((std::max(s.start.y, s.end.y) + pad - index_origin_.y) / index_cell_m_);
    for (int y = std::max(0, y0); y <= std::min(index_height_ - 1, y1); ++y) {
      for (int x = std::max(0, x0); x <= std::min(index_width_ - 1, x1); ++x) {
        index_[static_cast<std::size_t>(y) * index_width_ + x].push_back(i);
      }
    }
  }
}

Expected<LocalizationResult> MapMatcher::Match(const mapping::OccupancyGrid& local) const {
  return DoMatch(local, nullptr);
}

Expected<LocalizationResult> MapMatcher::MatchNear(const mapping::OccupancyGrid& local,
                                                   const Pose2& prior_T_global_local,
                                                   double search_radius_m,
                                                   double search_yaw_rad) const {
  if (!IsFinite(prior_T_global_local) || !(search_radius_m >= 0) || !(search_yaw_rad >= 0) ||
      !std::isfinite(search_radius_m) || !std::isfinite(search_yaw_rad)) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "MatchNear: the prior and the search window must be finite and >= 0");
  }
  const Prior prior{prior_T_global_local, search_radius_m, search_yaw_rad};
  return DoMatch(local, &prior);
}

Expected<LocalizationResult> MapMatcher::DoMatch(const mapping::OccupancyGrid& local,
                                                 const Prior* prior) const {
  const LocalizerOptions& o = options_;
  if (auto ok = mapping::Validate(local.geometry()); !ok) {
    return MakeError(ErrorCode::kInvalidArgument, "local map: {}", ok.error().message);
  }
  if (local.width() == 0 || local.height() == 0) {
    return MakeError(ErrorCode::kInvalidArgument, "local map is empty ({}x{} cells)", local.width(),
                     local.height());
  }
  const double ratio =
      std::max(local.resolution_m(), resolution_m_) / std::min(local.resolution_m(), resolution_m_);
  if (ratio > o.max_resolution_ratio) {
    return MakeError(ErrorCode::kUnsupported,
                     "local map resolution {} m and global map resolution {} m differ by more "
                     "than a factor {}",
                     local.resolution_m(), resolution_m_, o.max_resolution_ratio);
  }
  if (o.profile != "paper") return MatchLikelihood(local, prior);
  LocalizationResult result;
  result.global_angles = static_cast<int>(angles_.size());
  internal::MatchQuery q;
  q.segments = Vectorize(local, o);
  q.angles = ExtractAngles(q.segments, o);
  result.local_segments = static_cast<int>(q.segments.size());
  result.local_angles = static_cast<int>(q.angles.size());
  // Small local maps (few corners, little wall) are searched correlatively instead of by
  // angle votes.
  double wall_length = 0;
  for (const Segment& sg : q.segments) wall_length += sg.length_m();
  result.local_wall_length_m = wall_length;
  q.use_corr = o.correlative_below_angles > 0 &&
               static_cast<int>(q.angles.size()) < o.correlative_below_angles &&
               wall_length <= o.correlative_max_wall_length_m;
  if (q.segments.empty()) {
    result.reason = "the local map has no walls";
    return result;
  }
  if (angles_.empty()) {
    result.reason = "the global map has no corners";
    return result;
  }
  if (!q.use_corr && static_cast<int>(q.angles.size()) < o.min_local_angles) {
    result.reason = fmt::format("the local map has {} corner(s), {} needed", q.angles.size(),
                                o.min_local_angles);
    return result;
  }
  // Reference point of the local map: the length-weighted centroid of its segments.
  for (const Segment& s : q.segments) {
    q.ref += s.length_m() * s.centroid();
    q.total_length += s.length_m();
  }
  q.ref = q.ref / q.total_length;
  // Points along the local walls (every cell) for the agreement check.
  for (const Segment& seg : q.segments) {
    const int n = std::max(1, static_cast<int>(seg.length_m() / local.resolution_m()));
    for (int k = 0; k <= n; ++k) {
      q.surface.push_back(seg.start + (static_cast<double>(k) / n) * (seg.end - seg.start));
    }
  }
  internal::SearchWindow window;
  if (prior) {
    window = {prior->pose, prior->radius_m, prior->yaw_rad};
    q.prior = &window;
    q.prior_ref = prior->pose * q.ref;
  }
  const internal::GlobalView g{segments_,      angles_,       index_origin_, index_cell_m_,
                               index_width_,   index_height_, index_,        global_geometry_,
                               wall_distance_, global_cells_, resolution_m_};
  std::optional<internal::CorrelativeView> corr;
  if (q.use_corr) {
    CorrelativePoints points = CorrelativeLocalPoints(local, q.segments);
    if (points.walls.empty()) {
      result.reason = "the local map has no walls";
      return result;
    }
    q.corr_walls = std::move(points.walls);
    q.corr_free = std::move(points.free);
    q.corr_centre = points.centre;
    const auto& pyr = Pyramids();
    const bool filter = !prior && o.correlative_yaw_filter > 0;
    corr.emplace(internal::CorrelativeView{pyr.walls, pyr.free, pyr.x0, pyr.x1, pyr.y0, pyr.y1,
                                           filter ? &GlobalDirectionHistogram() : nullptr});
  }
  const std::optional<std::vector<internal::Peak>> peaks =
      q.use_corr ? internal::CorrelativePeaks(g, *corr, q, o, &result)
                 : internal::AnglePeaks(g, q, o, &result);
  if (!peaks) return result;
  result.candidates = internal::Verify(g, corr ? &*corr : nullptr, q, o, *peaks);
  if (result.candidates.empty()) {
    result.reason = "no candidate within the search window";
    return result;
  }
  internal::Decide(q.use_corr, o, &result);
  return result;
}

namespace internal {

double Agreement(const GlobalView& g, const MatchQuery& q, const Pose2& T) {
  if (q.surface.empty()) return 0.0;
  const double third_m = g.resolution_m / 3.0;
  double sum = 0;
  for (Point2 p : q.surface) {
    int dist = 255;
    mapping::CellState st = mapping::CellState::kUnknown;
    if (const auto c = g.geometry.WorldToCell(T * p)) {
      const std::size_t i = static_cast<std::size_t>(c->y) * g.geometry.width + c->x;
      dist = g.wall_distance[i];
      st = g.cells[i];
    }
    const double d = dist * third_m;
    if (d <= 0.1) {
      sum += 1;
    } else if (d <= 0.25) {
      sum += (0.25 - d) / 0.15;
    } else if (d > 0.3 && st == mapping::CellState::kFree) {
      sum -= 1;
    }
  }
  return std::clamp(sum / q.surface.size(), 0.0, 1.0);
}

double CorrelativeScore(const GlobalView& g, const CorrelativeView& c, const MatchQuery& q,
                        const Pose2& T) {
  const Pose2 Tc = T * Pose2{q.corr_centre.x, q.corr_centre.y, 0.0};
  int sum = 0;
  for (Point2 p : q.corr_walls) {
    const mapping::CellIndex cell = g.geometry.CellAt(Tc * p);
    sum += c.walls.at(0, cell.x, cell.y);
  }
  for (Point2 p : q.corr_free) {
    const mapping::CellIndex cell = g.geometry.CellAt(Tc * p);
    sum += c.free.at(0, cell.x, cell.y);
  }
  return sum / (100.0 * static_cast<double>(std::max<std::size_t>(1, q.corr_walls.size())));
}

std::optional<std::vector<Peak>> CorrelativePeaks(const GlobalView& g, const CorrelativeView& c,
                                                  const MatchQuery& q, const LocalizerOptions& o,
                                                  LocalizationResult* result) {
  const SearchWindow* prior = q.prior;
  CorrelativeQuery cq;
  cq.wall_points = q.corr_walls;
  cq.free_points = q.corr_free;
  cq.keep = std::max(2, o.correlative_keep);
  cq.distinct_xy_m = o.distinct_xy_m;
  cq.distinct_yaw_rad = DegToRad(o.distinct_yaw_deg);
  // Poses below (1 - margin) x the acceptance level cannot make the best one ambiguous.
  cq.min_score = static_cast<int>(std::floor((1.0 - o.ambiguity_margin) * o.correlative_min_score *
                                             100.0 * static_cast<double>(cq.wall_points.size())));
  if (prior) {
    const double step = DegToRad(o.correlative_yaw_step_deg);
    const double yaw0 = prior->pose.yaw_rad;
    for (double d = -prior->yaw_rad; d <= prior->yaw_rad + 1e-9; d += step)
      cq.yaws.push_back(NormalizeAngle(yaw0 + d));
    const Point2 centre = prior->pose * q.corr_centre;
    const double r = prior->radius_m;
    const mapping::CellIndex lo = g.geometry.CellAt(centre - Point2{r, r});
    const mapping::CellIndex hi = g.geometry.CellAt(centre + Point2{r, r});
    cq.x0 = std::max(c.x0, lo.x);
    cq.x1 = std::min(c.x1, hi.x);
    cq.y0 = std::max(c.y0, lo.y);
    cq.y1 = std::min(c.y1, hi.y);
  } else {
    cq.yaws = CorrelativeYaws(q, c.histogram, o);
    cq.x0 = c.x0;
    cq.x1 = c.x1;
    cq.y0 = c.y0;
    cq.y1 = c.y1;
  }
  const auto poses = SearchCorrelative(c.walls, c.free, g.geometry, cq);
  result->hypotheses = static_cast<std::int64_t>(cq.yaws.size());
  std::vector<Peak> peaks;
  const Point2 centre = q.corr_centre;
  for (const auto& pose : poses) {
    const double cs = std::cos(pose.yaw), sn = std::sin(pose.yaw);
    const Pose2 T{pose.centre.x - (cs * centre.x - sn * centre.y),
                  pose.centre.y - (sn * centre.x + cs * centre.y), pose.yaw};
    const Point2 landed = T * q.ref;
    peaks.push_back({landed.x, landed.y, pose.yaw,
                     pose.score / (100.0 * static_cast<double>(q.corr_walls.size()))});
  }
  if (peaks.empty()) {
    result->reason = fmt::format("no pose explains {:.0f}% of the local walls (correlative search)",
                                 100 * o.correlative_min_score);
    return std::nullopt;
  }
  return peaks;
}

// Every yaw step, less the rotations that do not line the local wall directions up with the
// global ones (circular correlation of length-weighted direction histograms, 1 degree bins,
// below correlative_yaw_filter of the best).
std::vector<double> CorrelativeYaws(const MatchQuery& q, const std::vector<double>* histogram,
                                    const LocalizerOptions& o) {
  const double step = DegToRad(o.correlative_yaw_step_deg);
  const int n = std::max(1, static_cast<int>(std::lround(2 * kPi / step)));
  std::vector<double> corr(static_cast<std::size_t>(n), 1.0);
  if (o.correlative_yaw_filter > 0) {
    const std::vector<double>& gh = *histogram;
    std::vector<double> lh(360, 0.0);
    for (const Segment& sg : q.segments) {
      const int bin =
          static_cast<int>(std::floor(RadToDeg(NormalizeAngle(sg.direction_rad())) + 180.0)) % 360;
      lh[static_cast<std::size_t>(std::max(0, bin))] += sg.length_m();
    }
    double best = 0;
    for (int k = 0; k < n; ++k) {
      const int shift = static_cast<int>(std::lround(RadToDeg(k * 2 * kPi / n)));  // -pi + yaw
      double c = 0;
      for (int b = 0; b < 360; ++b) {
        if (lh[static_cast<std::size_t>(b)] == 0) continue;
        // A local wall at direction d lands at d + yaw; yaw = -pi + k * step.
        c += lh[static_cast<std::size_t>(b)] *
             gh[static_cast<std::size_t>(((b + shift + 180) % 360 + 360) % 360)];
      }
      corr[static_cast<std::size_t>(k)] = c;
      best = std::max(best, c);
    }
    for (double& c : corr) c = best > 0 ? c / best : 1.0;
  }
  std::vector<double> yaws;
  for (int k = 0; k < n; ++k) {
    if (corr[static_cast<std::size_t>(k)] >= o.correlative_yaw_filter)
      yaws.push_back(NormalizeAngle(-kPi + k * 2 * kPi / n));
  }
  return yaws;
}

void Decide(bool correlative, const LocalizerOptions& o, LocalizationResult* result) {
  LocalizationResult& r = *result;
  const Candidate& best = r.candidates.front();
  r.T_global_local = best.T_global_local;
  r.score = best.score;
  const double second = r.candidates.size() > 1 ? r.candidates[1].score : 0.0;
  r.confidence = best.score > 0 ? std::clamp((best.score - second) / best.score, 0.0, 1.0) : 0;
  if (correlative && best.score < o.correlative_min_score) {
    r.status = LocalizationResult::kNotLocalized;
    r.reason = fmt::format(
        "the best pose explains {:.0f}% of the local walls (correlative search, need {:.0f}%)",
        100 * best.score, 100 * o.correlative_min_score);
  } else if (correlative) {
    if (r.confidence < o.ambiguity_margin) {
      r.status = LocalizationResult::kAmbiguous;
      r.reason = fmt::format(
          "runner-up explains {:.0f}% of the local walls against {:.0f}% (margin {:.2f} "
          "< {:.2f}, correlative search)",
          100 * second, 100 * best.score, r.confidence, o.ambiguity_margin);
    } else {
      r.status = LocalizationResult::kLocalized;
    }
  } else if (best.matched_fraction < o.min_matched_fraction) {
    r.status = LocalizationResult::kNotLocalized;
    r.reason = fmt::format("only {:.0f}% of the local walls match the global map",
                           100 * best.matched_fraction);
  } else if (best.agreement < o.min_agreement) {
    r.status = LocalizationResult::kNotLocalized;
    r.reason = fmt::format(
        "only {:.0f}% of the local walls land on global walls at the best pose (need {:.0f}%)",
        100 * best.agreement, 100 * o.min_agreement);
  } else if (r.confidence < o.ambiguity_margin) {
    r.status = LocalizationResult::kAmbiguous;
    r.reason = fmt::format("runner-up scores {:.1f} against {:.1f} (margin {:.2f} < {:.2f})",
                           second, best.score, r.confidence, o.ambiguity_margin);
  } else {
    r.status = LocalizationResult::kLocalized;
  }
}

}  // namespace internal
}  // namespace floornav::localization
