#include "floornav/localization/map_matcher.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "floornav/localization/internal/correlative.h"
#include "floornav/localization/internal/wall_mask.h"

namespace floornav::localization {
namespace {

// A pose hypothesis, stored as where the local map's reference point (the centroid of its
// segments) lands in the global map and the yaw: origin-independent coordinates.
struct Hypothesis {
  double x, y, yaw, weight;
  double density = 0;
};

// Open-addressing table from a 64-bit bin key to a range of a sorted array.
class BinTable {
 public:
  explicit BinTable(std::size_t n) {
    std::size_t cap = 16;
    while (cap < 2 * n + 1) cap <<= 1;
    keys_.assign(cap, kEmpty);
    ranges_.assign(cap, {0, 0});
    mask_ = cap - 1;
  }
  void Insert(std::uint64_t key, int begin, int end) {
    std::size_t i = Hash(key) & mask_;
    while (keys_[i] != kEmpty) i = (i + 1) & mask_;
    keys_[i] = key;
    ranges_[i] = {begin, end};
  }
  const std::pair<int, int>* Find(std::uint64_t key) const {
    std::size_t i = Hash(key) & mask_;
    while (keys_[i] != kEmpty) {
      if (keys_[i] == key) return &ranges_[i];
      i = (i + 1) & mask_;
    }
    return nullptr;
  }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
  static std::size_t Hash(std::uint64_t k) {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return static_cast<std::size_t>(k);
  }
  std::vector<std::uint64_t> keys_;
  std::vector<std::pair<int, int>> ranges_;
  std::size_t mask_ = 0;
};

std::uint64_t BinKey(int ix, int iy, int it) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(ix) & 0x1fffff) << 42) |
         (static_cast<std::uint64_t>(static_cast<std::uint32_t>(iy) & 0x1fffff) << 21) |
         (static_cast<std::uint64_t>(static_cast<std::uint32_t>(it) & 0x1fffff));
}

Segment Transform(const Pose2& T, const Segment& s) {
  Segment out = s;
  out.start = T * s.start;
  out.end = T * s.end;
  return out;
}

double LineDistance(Point2 p, const Segment& s) {
  const Point2 d = s.end - s.start;
  const double len = Norm(d);
  if (len <= 0) return Distance(p, s.start);
  return std::abs(Cross(d, p - s.start)) / len;
}

struct MatchTerm {
  int global = -1;
  double term = 0;
};

}  // namespace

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
  auto thin = [](std::vector<Point2>& pts, double spacing) {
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
  };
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
  thin(out.walls, o.correlative_point_spacing_m);
  thin(out.free, o.correlative_free_spacing_m);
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
  if (!(o.max_resolution_ratio >= 1))
    return MakeError(ErrorCode::kConfig, "max_resolution_ratio must be >= 1");
  return {};
}

MapMatcher::MapMatcher(const mapping::OccupancyGrid& global, LocalizerOptions options)
    : options_(options),
      resolution_m_(global.resolution_m()),
      corr_(std::make_shared<CorrelativeState>()) {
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
  LocalizationResult result;
  result.global_angles = static_cast<int>(angles_.size());
  const std::vector<Segment> local_segments = Vectorize(local, o);
  const std::vector<Angle> local_angles = ExtractAngles(local_segments, o);
  result.local_segments = static_cast<int>(local_segments.size());
  result.local_angles = static_cast<int>(local_angles.size());
  // Small local maps (few corners, little wall) are searched correlatively instead of by
  // angle votes.
  double wall_length = 0;
  for (const Segment& sg : local_segments) wall_length += sg.length_m();
  result.local_wall_length_m = wall_length;
  const bool use_corr = o.correlative_below_angles > 0 &&
                        static_cast<int>(local_angles.size()) < o.correlative_below_angles &&
                        wall_length <= o.correlative_max_wall_length_m;
  if (local_segments.empty()) {
    result.reason = "the local map has no walls";
    return result;
  }
  if (angles_.empty()) {
    result.reason = "the global map has no corners";
    return result;
  }
  if (!use_corr && static_cast<int>(local_angles.size()) < o.min_local_angles) {
    result.reason = fmt::format("the local map has {} corner(s), {} needed", local_angles.size(),
                                o.min_local_angles);
    return result;
  }
  // Reference point of the local map: the length-weighted centroid of its segments.
  Point2 ref;
  double total_length = 0;
  for (const Segment& s : local_segments) {
    ref += s.length_m() * s.centroid();
    total_length += s.length_m();
  }
  ref = ref / total_length;

  // Points along the local walls (every cell) for the agreement check.
  std::vector<Point2> local_surface;
  for (const Segment& seg : local_segments) {
    const int n = std::max(1, static_cast<int>(seg.length_m() / local.resolution_m()));
    for (int k = 0; k <= n; ++k) {
      local_surface.push_back(seg.start + (static_cast<double>(k) / n) * (seg.end - seg.start));
    }
  }
  const double third_m = resolution_m_ / 3.0;
  auto agreement = [&](const Pose2& T) {
    if (local_surface.empty()) return 0.0;
    double sum = 0;
    auto lookup = [&](Point2 p, int& dist, mapping::CellState& st) {
      const auto c = global_geometry_.WorldToCell(p);
      if (!c) {
        dist = 255;
        st = mapping::CellState::kUnknown;
        return;
      }
      const std::size_t i = static_cast<std::size_t>(c->y) * global_geometry_.width + c->x;
      dist = wall_distance_[i];
      st = global_cells_[i];
    };
    for (Point2 p : local_surface) {
      int dist;
      mapping::CellState st;
      lookup(T * p, dist, st);
      const double d = dist * third_m;
      if (d <= 0.1) {
        sum += 1;
      } else if (d <= 0.25) {
        sum += (0.25 - d) / 0.15;
      } else if (d > 0.3 && st == mapping::CellState::kFree) {
        sum -= 1;
      }
    }
    return std::clamp(sum / local_surface.size(), 0.0, 1.0);
  };

  const double distinct_xy = o.distinct_xy_m;
  const double distinct_yaw = DegToRad(o.distinct_yaw_deg);
  auto same_pose = [&](double x1, double y1, double t1, double x2, double y2, double t2) {
    return std::hypot(x1 - x2, y1 - y2) < distinct_xy &&
           std::abs(AngleDifference(t1, t2)) < distinct_yaw;
  };
  struct Peak {
    double x, y, yaw, vote;
  };
  std::vector<Peak> peaks;
  Point2 prior_ref;
  if (prior) prior_ref = prior->pose * ref;
  // Correlative search (step 3b): the best few poses of the local walls on the global map.
  CorrelativePoints corr_points;
  if (use_corr) {
    corr_points = CorrelativeLocalPoints(local, local_segments);
    if (corr_points.walls.empty()) {
      result.reason = "the local map has no walls";
      return result;
    }
    const auto& pyr = Pyramids();
    internal::CorrelativeQuery q;
    q.wall_points = corr_points.walls;
    q.free_points = corr_points.free;
    q.keep = std::max(2, o.correlative_keep);
    q.distinct_xy_m = o.distinct_xy_m;
    q.distinct_yaw_rad = DegToRad(o.distinct_yaw_deg);
    // Poses below (1 - margin) x the acceptance level cannot make the best one ambiguous.
    q.min_score = static_cast<int>(std::floor((1.0 - o.ambiguity_margin) * o.correlative_min_score *
                                              100.0 * static_cast<double>(q.wall_points.size())));
    const double step = DegToRad(o.correlative_yaw_step_deg);
    if (prior) {
      const double yaw0 = prior->pose.yaw_rad;
      for (double d = -prior->yaw_rad; d <= prior->yaw_rad + 1e-9; d += step)
        q.yaws.push_back(NormalizeAngle(yaw0 + d));
      const Point2 centre = prior->pose * corr_points.centre;
      const double r = prior->radius_m;
      const mapping::CellIndex lo = global_geometry_.CellAt(centre - Point2{r, r});
      const mapping::CellIndex hi = global_geometry_.CellAt(centre + Point2{r, r});
      q.x0 = std::max(pyr.x0, lo.x);
      q.x1 = std::min(pyr.x1, hi.x);
      q.y0 = std::max(pyr.y0, lo.y);
      q.y1 = std::min(pyr.y1, hi.y);
    } else {
      const int n = std::max(1, static_cast<int>(std::lround(2 * kPi / step)));
      // Yaw prefilter: rotations that line the local wall directions up with the global ones
      // (circular correlation of length-weighted direction histograms, 1 degree bins).
      std::vector<double> corr(static_cast<std::size_t>(n), 1.0);
      if (o.correlative_yaw_filter > 0) {
        const auto& gh = GlobalDirectionHistogram();
        std::vector<double> lh(360, 0.0);
        for (const Segment& sg : local_segments) {
          const int bin =
              static_cast<int>(std::floor(RadToDeg(NormalizeAngle(sg.direction_rad())) + 180.0)) %
              360;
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
      for (int k = 0; k < n; ++k) {
        if (corr[static_cast<std::size_t>(k)] >= o.correlative_yaw_filter)
          q.yaws.push_back(NormalizeAngle(-kPi + k * 2 * kPi / n));
      }
      q.x0 = pyr.x0;
      q.x1 = pyr.x1;
      q.y0 = pyr.y0;
      q.y1 = pyr.y1;
    }
    const auto poses = internal::SearchCorrelative(pyr.walls, pyr.free, global_geometry_, q);
    result.hypotheses = static_cast<std::int64_t>(q.yaws.size());
    for (const auto& cp : poses) {
      const double c = std::cos(cp.yaw), sn = std::sin(cp.yaw);
      const Pose2 T{cp.centre.x - (c * corr_points.centre.x - sn * corr_points.centre.y),
                    cp.centre.y - (sn * corr_points.centre.x + c * corr_points.centre.y), cp.yaw};
      const Point2 landed = T * ref;
      peaks.push_back({landed.x, landed.y, cp.yaw,
                       cp.score / (100.0 * static_cast<double>(corr_points.walls.size()))});
    }
    if (peaks.empty()) {
      result.reason =
          fmt::format("no pose explains {:.0f}% of the local walls (correlative search)",
                      100 * o.correlative_min_score);
      return result;
    }
  }
  // Score of a pose on the correlative grids, per local wall point (<= 1).
  auto corr_score = [&](const Pose2& T) {
    const auto& pyr = Pyramids();
    const Pose2 Tc = T * Pose2{corr_points.centre.x, corr_points.centre.y, 0.0};
    int sum = 0;
    for (Point2 p : corr_points.walls) {
      const mapping::CellIndex c = global_geometry_.CellAt(Tc * p);
      sum += pyr.walls.at(0, c.x, c.y);
    }
    for (Point2 p : corr_points.free) {
      const mapping::CellIndex c = global_geometry_.CellAt(Tc * p);
      sum += pyr.free.at(0, c.x, c.y);
    }
    return sum / (100.0 * static_cast<double>(std::max<std::size_t>(1, corr_points.walls.size())));
  };

  // --- Hypotheses (eq. 12) ---
  if (!use_corr) {
    std::vector<Hypothesis> hyps;
    hyps.reserve(local_angles.size() * angles_.size() / 2 + 16);
    for (const Angle& la : local_angles) {
      for (const Angle& ga : angles_) {
        const double damp = std::abs(la.amplitude_deg - ga.amplitude_deg);
        if (damp > o.max_amplitude_difference_deg) continue;
        const double yaw = NormalizeAngle(ga.orientation_rad - la.orientation_rad);
        const double c = std::cos(yaw), s = std::sin(yaw);
        // Where ref lands: ga.vertex + R * (ref - la.vertex).
        const Point2 d = ref - la.vertex;
        const double x = ga.vertex.x + c * d.x - s * d.y;
        const double y = ga.vertex.y + s * d.x + c * d.y;
        if (prior) {
          if (std::hypot(x - prior_ref.x, y - prior_ref.y) > prior->radius_m) continue;
          if (std::abs(AngleDifference(yaw, prior->pose.yaw_rad)) > prior->yaw_rad) continue;
        }
        hyps.push_back({x, y, yaw, o.vote_height * std::exp(-damp / o.amplitude_scale_deg)});
      }
    }
    result.hypotheses = static_cast<std::int64_t>(hyps.size());
    if (hyps.empty()) {
      result.reason = "no pair of local and global corners agrees";
      return result;
    }

    // --- Summed Gaussians, evaluated at the hypotheses (binned: 3 sigma bins, 2 per axis) ---
    const double sxy = o.sigma_xy_m;
    const double sth = DegToRad(o.sigma_theta_deg);
    const double bxy = 3 * sxy;
    const int n_theta = std::max(1, static_cast<int>(std::floor(2 * kPi / (3 * sth))));
    const double bth = 2 * kPi / n_theta;
    struct Binned {
      std::uint64_t key;
      int index;
    };
    std::vector<Binned> binned(hyps.size());
    auto bin_of = [&](const Hypothesis& h, int& ix, int& iy, int& it, double& fx, double& fy,
                      double& ft) {
      const double gx = h.x / bxy, gy = h.y / bxy, gt = (h.yaw + kPi) / bth;
      ix = static_cast<int>(std::floor(gx));
      iy = static_cast<int>(std::floor(gy));
      it = static_cast<int>(std::floor(gt)) % n_theta;
      if (it < 0) it += n_theta;
      fx = gx - std::floor(gx);
      fy = gy - std::floor(gy);
      ft = gt - std::floor(gt);
    };
    for (std::size_t i = 0; i < hyps.size(); ++i) {
      int ix, iy, it;
      double fx, fy, ft;
      bin_of(hyps[i], ix, iy, it, fx, fy, ft);
      binned[i] = {BinKey(ix, iy, it), static_cast<int>(i)};
    }
    std::sort(binned.begin(), binned.end(),
              [](const Binned& a, const Binned& b) { return a.key < b.key; });
    BinTable table(binned.size());
    for (std::size_t i = 0; i < binned.size();) {
      std::size_t j = i;
      while (j < binned.size() && binned[j].key == binned[i].key) ++j;
      table.Insert(binned[i].key, static_cast<int>(i), static_cast<int>(j));
      i = j;
    }
    const double inv2sxy = 1.0 / (2 * sxy * sxy);
    const double inv2sth = 1.0 / (2 * sth * sth);
    // Visits the hypotheses near h (its bin and the nearer neighbour bin along each axis).
    auto for_neighbours = [&](const Hypothesis& h, auto&& fn) {
      int ix, iy, it;
      double fx, fy, ft;
      bin_of(h, ix, iy, it, fx, fy, ft);
      const int ox = fx < 0.5 ? -1 : 1, oy = fy < 0.5 ? -1 : 1, ot = ft < 0.5 ? -1 : 1;
      for (int a = 0; a < 2; ++a) {
        for (int b = 0; b < 2; ++b) {
          for (int c = 0; c < (n_theta > 1 ? 2 : 1); ++c) {
            const int tt = ((it + c * ot) % n_theta + n_theta) % n_theta;
            const auto* range = table.Find(BinKey(ix + a * ox, iy + b * oy, tt));
            if (!range) continue;
            for (int k = range->first; k < range->second; ++k) fn(hyps[binned[k].index]);
          }
        }
      }
    };
    for (Hypothesis& h : hyps) {
      double sum = 0;
      for_neighbours(h, [&](const Hypothesis& q) {
        const double dx = q.x - h.x, dy = q.y - h.y;
        const double dt = AngleDifference(q.yaw, h.yaw);
        sum += q.weight * std::exp(-(dx * dx + dy * dy) * inv2sxy - dt * dt * inv2sth);
      });
      h.density = sum;
    }

    // --- Maxima: best hypotheses, mutually distinct, each moved to its local weighted mean ---
    std::vector<int> order(hyps.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return hyps[a].density > hyps[b].density; });
    // Prescreen (our addition): the densest hypotheses are re-ranked by density times a quick,
    // forgiving agreement check on a few dozen local wall points, so that a true pose supported
    // by a single well-matched corner is not crowded out by chance coincidences of angles.
    if (o.prescreen_hypotheses > 0 && !local_surface.empty()) {
      const std::size_t m =
          std::min(order.size(), static_cast<std::size_t>(o.prescreen_hypotheses));
      const std::size_t stride = std::max<std::size_t>(1, local_surface.size() / 48);
      std::vector<Point2> probe;
      for (std::size_t i = 0; i < local_surface.size(); i += stride)
        probe.push_back(local_surface[i]);
      std::vector<double> rank(hyps.size(), 0.0);
      for (std::size_t k = 0; k < m; ++k) {
        const Hypothesis& h = hyps[order[k]];
        const double c = std::cos(h.yaw), sn = std::sin(h.yaw);
        const Pose2 T{h.x - (c * ref.x - sn * ref.y), h.y - (sn * ref.x + c * ref.y), h.yaw};
        double sum = 0;
        for (Point2 p : probe) {
          const auto cell = global_geometry_.WorldToCell(T * p);
          if (!cell) continue;
          const std::size_t i =
              static_cast<std::size_t>(cell->y) * global_geometry_.width + cell->x;
          const double d = wall_distance_[i] * third_m;
          if (d <= 0.3) {
            sum += 1;
          } else if (d > 0.5 && global_cells_[i] == mapping::CellState::kFree) {
            sum -= 1;
          }
        }
        rank[order[k]] = h.density * (0.05 + std::max(0.0, sum / probe.size()));
      }
      std::sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(m),
                [&](int a, int b) { return rank[a] > rank[b]; });
    }
    for (int idx : order) {
      if (static_cast<int>(peaks.size()) >= o.top_candidates) break;
      const Hypothesis& h = hyps[idx];
      bool dup = false;
      for (const Peak& p : peaks) {
        if (same_pose(p.x, p.y, p.yaw, h.x, h.y, h.yaw)) {
          dup = true;
          break;
        }
      }
      if (dup) continue;
      // One mean-shift step.
      double wsum = 0, mx = 0, my = 0, mc = 0, ms = 0;
      for_neighbours(h, [&](const Hypothesis& q) {
        const double dx = q.x - h.x, dy = q.y - h.y;
        const double dt = AngleDifference(q.yaw, h.yaw);
        const double w = q.weight * std::exp(-(dx * dx + dy * dy) * inv2sxy - dt * dt * inv2sth);
        wsum += w;
        mx += w * q.x;
        my += w * q.y;
        mc += w * std::cos(dt);
        ms += w * std::sin(dt);
      });
      Peak p{h.x, h.y, h.yaw, h.density};
      if (wsum > 0) {
        p.x = mx / wsum;
        p.y = my / wsum;
        p.yaw = NormalizeAngle(h.yaw + std::atan2(ms, mc));
      }
      peaks.push_back(p);
    }
  }  // !use_corr

  // --- Verification by segment matching (eq. 13), with least-squares refinement ---
  const double angle_thr = DegToRad(o.segment_angle_threshold_deg);
  std::vector<int> stamp(segments_.size(), -1);
  int stamp_id = 0;
  std::vector<int> near;
  // Best eq. 13 term per local segment under pose T.
  auto match_all = [&](const Pose2& T, std::vector<MatchTerm>& terms) {
    terms.assign(local_segments.size(), {});
    for (std::size_t i = 0; i < local_segments.size(); ++i) {
      const Segment s = Transform(T, local_segments[i]);
      const double ls = s.length_m();
      const double dir = s.direction_rad();
      const Point2 c = s.centroid();
      ++stamp_id;
      near.clear();
      const int x0 = static_cast<int>(
          std::floor((std::min(s.start.x, s.end.x) - index_origin_.x) / index_cell_m_));
      const int x1 = static_cast<int>(
          std::floor((std::max(s.start.x, s.end.x) - index_origin_.x) / index_cell_m_));
      const int y0 = static_cast<int>(
          std::floor((std::min(s.start.y, s.end.y) - index_origin_.y) / index_cell_m_));
      const int y1 = static_cast<int>(
          std::floor((std::max(s.start.y, s.end.y) - index_origin_.y) / index_cell_m_));
      for (int y = std::max(0, y0); y <= std::min(index_height_ - 1, y1); ++y) {
        for (int x = std::max(0, x0); x <= std::min(index_width_ - 1, x1); ++x) {
          for (int g : index_[static_cast<std::size_t>(y) * index_width_ + x]) {
            if (stamp[g] == stamp_id) continue;
            stamp[g] = stamp_id;
            near.push_back(g);
          }
        }
      }
      for (int g : near) {
        const Segment& gs = segments_[g];
        const double dth = std::abs(AngleDifference(gs.direction_rad(), dir));
        if (dth >= angle_thr) continue;
        const double lg = gs.length_m();
        if (Distance(gs.centroid(), c) >= 0.5 * std::max(ls, lg)) continue;
        // Largest distance of the shorter segment's ends from the longer one's line.
        const double maxd = ls <= lg ? std::max(LineDistance(s.start, gs), LineDistance(s.end, gs))
                                     : std::max(LineDistance(gs.start, s), LineDistance(gs.end, s));
        if (maxd >= o.segment_max_distance_m) continue;
        const double term = o.K * std::exp(-RadToDeg(dth) / o.K1_deg) * std::exp(-maxd / o.K2_m);
        if (term > terms[i].term) terms[i] = {g, term};
      }
    }
  };
  // Gauss-Newton on point-to-line distances of matched local segments; rotation about the
  // transformed reference point keeps the problem well conditioned.
  auto refine_step = [&](Pose2& T, const std::vector<MatchTerm>& terms) {
    double A[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    double bvec[3] = {0, 0, 0};
    const Point2 pivot = T * ref;
    int used = 0;
    for (std::size_t i = 0; i < local_segments.size(); ++i) {
      if (terms[i].global < 0) continue;
      const Segment& gs = segments_[terms[i].global];
      const Point2 gd = gs.end - gs.start;
      const double glen = Norm(gd);
      if (glen <= 0) continue;
      const Point2 n{-gd.y / glen, gd.x / glen};
      const Segment s = Transform(T, local_segments[i]);
      const double wgt = s.length_m() / 3.0;
      for (double t : {0.0, 0.5, 1.0}) {
        const Point2 q = s.start + t * (s.end - s.start);
        const double r = Dot(n, q - gs.start);
        const Point2 rq = q - pivot;
        const double J[3] = {n.x, n.y, n.x * -rq.y + n.y * rq.x};
        for (int u = 0; u < 3; ++u) {
          bvec[u] -= wgt * J[u] * r;
          for (int v = 0; v < 3; ++v) A[u][v] += wgt * J[u] * J[v];
        }
      }
      ++used;
    }
    if (used < 2) return;
    const double trace = A[0][0] + A[1][1] + A[2][2];
    for (int u = 0; u < 3; ++u) A[u][u] += 1e-6 * trace + 1e-12;
    // Cramer's rule.
    auto det3 = [](const double m[3][3]) {
      return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
             m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
             m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    };
    const double det = det3(A);
    if (!(std::abs(det) > 0)) return;
    double sol[3];
    for (int k = 0; k < 3; ++k) {
      double M[3][3];
      for (int u = 0; u < 3; ++u)
        for (int v = 0; v < 3; ++v) M[u][v] = v == k ? bvec[u] : A[u][v];
      sol[k] = det3(M) / det;
    }
    if (!std::isfinite(sol[0]) || !std::isfinite(sol[1]) || !std::isfinite(sol[2])) return;
    // New pose: rotate by sol[2] about pivot, then translate by (sol[0], sol[1]).
    const Pose2 delta_rot{pivot.x - (std::cos(sol[2]) * pivot.x - std::sin(sol[2]) * pivot.y),
                          pivot.y - (std::sin(sol[2]) * pivot.x + std::cos(sol[2]) * pivot.y),
                          sol[2]};
    const Pose2 delta{delta_rot.x + sol[0], delta_rot.y + sol[1], delta_rot.yaw_rad};
    T = delta * T;
    T.yaw_rad = NormalizeAngle(T.yaw_rad);
  };

  std::vector<Candidate> candidates;
  std::vector<MatchTerm> terms;
  for (const Peak& p : peaks) {
    const double c = std::cos(p.yaw), s = std::sin(p.yaw);
    Pose2 T{p.x - (c * ref.x - s * ref.y), p.y - (s * ref.x + c * ref.y), p.yaw};
    const Pose2 unrefined = T;
    for (int it = 0; it < o.refine_iterations; ++it) {
      match_all(T, terms);
      refine_step(T, terms);
    }
    // A correlative pose is already on the 1-cell, 1-step lattice: refinement (unconstrained
    // along a corridor) is kept only when it stays near and scores no worse.
    if (use_corr && (Distance(T * ref, unrefined * ref) > 2 * resolution_m_ ||
                     std::abs(AngleDifference(T.yaw_rad, unrefined.yaw_rad)) >
                         DegToRad(2 * o.correlative_yaw_step_deg) ||
                     corr_score(T) < corr_score(unrefined))) {
      T = unrefined;
    }
    match_all(T, terms);
    Candidate cand;
    cand.T_global_local = T;
    cand.angle_vote = p.vote;
    double matched_len = 0;
    for (std::size_t i = 0; i < local_segments.size(); ++i) {
      cand.segment_score += terms[i].term;
      if (terms[i].global >= 0) matched_len += local_segments[i].length_m();
    }
    cand.matched_fraction = matched_len / total_length;
    cand.agreement = agreement(T);
    cand.score = use_corr ? corr_score(T) : (cand.angle_vote + cand.segment_score) * cand.agreement;
    if (prior) {
      const Point2 landed = T * ref;
      if (Distance(landed, prior_ref) > prior->radius_m ||
          std::abs(AngleDifference(T.yaw_rad, prior->pose.yaw_rad)) > prior->yaw_rad)
        continue;
    }
    candidates.push_back(cand);
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
  // Refinement may have merged peaks: keep mutually distinct poses only.
  std::vector<Candidate> distinct;
  for (const Candidate& cand : candidates) {
    const Point2 pc = cand.T_global_local * ref;
    bool dup = false;
    for (const Candidate& kept : distinct) {
      const Point2 pk = kept.T_global_local * ref;
      if (same_pose(pc.x, pc.y, cand.T_global_local.yaw_rad, pk.x, pk.y,
                    kept.T_global_local.yaw_rad)) {
        dup = true;
        break;
      }
    }
    if (!dup) distinct.push_back(cand);
  }
  result.candidates = std::move(distinct);
  if (result.candidates.empty()) {
    result.reason = "no candidate within the search window";
    return result;
  }
  const Candidate& best = result.candidates.front();
  result.T_global_local = best.T_global_local;
  result.score = best.score;
  const double second = result.candidates.size() > 1 ? result.candidates[1].score : 0.0;
  result.confidence = best.score > 0 ? std::clamp((best.score - second) / best.score, 0.0, 1.0) : 0;
  if (use_corr && best.score < o.correlative_min_score) {
    result.status = LocalizationResult::kNotLocalized;
    result.reason = fmt::format(
        "the best pose explains {:.0f}% of the local walls (correlative search, need {:.0f}%)",
        100 * best.score, 100 * o.correlative_min_score);
  } else if (use_corr) {
    if (result.confidence < o.ambiguity_margin) {
      result.status = LocalizationResult::kAmbiguous;
      result.reason = fmt::format(
          "runner-up explains {:.0f}% of the local walls against {:.0f}% (margin {:.2f} "
          "< {:.2f}, correlative search)",
          100 * second, 100 * best.score, result.confidence, o.ambiguity_margin);
    } else {
      result.status = LocalizationResult::kLocalized;
    }
  } else if (best.matched_fraction < o.min_matched_fraction) {
    result.status = LocalizationResult::kNotLocalized;
    result.reason = fmt::format("only {:.0f}% of the local walls match the global map",
                                100 * best.matched_fraction);
  } else if (best.agreement < o.min_agreement) {
    result.status = LocalizationResult::kNotLocalized;
    result.reason = fmt::format(
        "only {:.0f}% of the local walls land on global walls at the best pose (need {:.0f}%)",
        100 * best.agreement, 100 * o.min_agreement);
  } else if (result.confidence < o.ambiguity_margin) {
    result.status = LocalizationResult::kAmbiguous;
    result.reason = fmt::format("runner-up scores {:.1f} against {:.1f} (margin {:.2f} < {:.2f})",
                                second, best.score, result.confidence, o.ambiguity_margin);
  } else {
    result.status = LocalizationResult::kLocalized;
  }
  return result;
}

}  // namespace floornav::localization
