// The likelihood profile (map_matcher.h, "profile"): hypotheses from the angle votes (eq. 12)
// and from a branch-and-bound correlative search over the whole map and all headings, each
// refined by a local search on the global map's likelihood field and ranked by its field score;
// localized only when the best pose beats the next distinct one by field_margin.
#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <vector>

#include "floornav/localization/internal/correlative.h"
#include "floornav/localization/internal/likelihood_field.h"
#include "floornav/localization/internal/match_steps.h"
#include "floornav/localization/map_matcher.h"

namespace floornav::localization {

struct MapMatcher::FieldState {
  std::once_flag once;
  internal::LikelihoodField field;
  internal::FieldSearchGrids grids;
  std::vector<double> directions;  // WallDirectionHistogram of the global map
};

namespace {

constexpr double kDirectionSigmaDeg = 3.0;  // smoothing of the wall direction histograms

// A free local point within half a global cell of a global occupied cell's centre is on it.
internal::FieldScoring Scoring(const LocalizerOptions& o, double global_resolution_m) {
  return {o.field_sigma_m, o.field_free_cost, 0.5 * global_resolution_m};
}

Point2 Centroid(const std::vector<Point2>& pts) {
  Point2 c;
  for (Point2 p : pts) c += p;
  return pts.empty() ? c : c / static_cast<double>(pts.size());
}

// The pose whose rotation about the local point `centre` puts it at `landed` with `yaw`.
Pose2 PoseLanding(Point2 centre, Point2 landed, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {landed.x - (c * centre.x - s * centre.y), landed.y - (s * centre.x + c * centre.y), yaw};
}

// The branch-and-bound search's poses (whole map, every heading; or the prior's window).
std::vector<Pose2> SearchPoses(const internal::FieldSearchGrids& grids,
                               const internal::FieldPoints& points,
                               const internal::SearchWindow* prior, const std::vector<double>& yaws,
                               double floor_score, const LocalizerOptions& o) {
  const mapping::GridGeometry& geometry = grids.geometry;
  const Point2 centre = Centroid(points.walls);
  internal::CorrelativeQuery cq;
  for (Point2 p : points.walls) cq.wall_points.push_back(p - centre);
  // Free points are left to the field score: at the leaves they would cost more than the walls.
  cq.keep = std::max(2, o.field_search_keep);
  cq.distinct_xy_m = o.distinct_xy_m;
  cq.distinct_yaw_rad = DegToRad(o.distinct_yaw_deg);
  // Poses scoring below floor_score per wall point are not searched for.
  cq.min_score = static_cast<int>(
      std::floor(floor_score * 100.0 * static_cast<double>(cq.wall_points.size())));
  const double step = DegToRad(o.field_search_yaw_step_deg);
  cq.x0 = grids.x0;
  cq.x1 = grids.x1;
  cq.y0 = grids.y0;
  cq.y1 = grids.y1;
  if (prior) {
    for (double d = -prior->yaw_rad; d <= prior->yaw_rad + 1e-9; d += step)
      cq.yaws.push_back(NormalizeAngle(prior->pose.yaw_rad + d));
    const Point2 landed = prior->pose * centre;
    const double r = prior->radius_m;
    const mapping::CellIndex lo = geometry.CellAt(landed - Point2{r, r});
    const mapping::CellIndex hi = geometry.CellAt(landed + Point2{r, r});
    cq.x0 = std::max(cq.x0, lo.x);
    cq.x1 = std::min(cq.x1, hi.x);
    cq.y0 = std::max(cq.y0, lo.y);
    cq.y1 = std::min(cq.y1, hi.y);
  } else {
    cq.yaws = yaws;
  }
  std::vector<Pose2> out;
  for (const auto& p : internal::SearchCorrelative(grids.walls, grids.free, geometry, cq))
    out.push_back(PoseLanding(centre, p.centre, p.yaw));
  return out;
}

// The angle votes' maxima as poses (none when either map lacks corners).
std::vector<std::pair<Pose2, double>> AnglePoses(const internal::GlobalView& g,
                                                 const mapping::OccupancyGrid& local,
                                                 const internal::SearchWindow* prior,
                                                 const LocalizerOptions& o,
                                                 LocalizationResult* result) {
  std::vector<std::pair<Pose2, double>> out;
  internal::MatchQuery q;
  q.segments = Vectorize(local, o);
  q.angles = ExtractAngles(q.segments, o);
  result->local_segments = static_cast<int>(q.segments.size());
  result->local_angles = static_cast<int>(q.angles.size());
  for (const Segment& s : q.segments) {
    q.ref += s.length_m() * s.centroid();
    q.total_length += s.length_m();
  }
  result->local_wall_length_m = q.total_length;
  if (g.angles.empty() || static_cast<int>(q.angles.size()) < o.min_local_angles) return out;
  q.ref = q.ref / q.total_length;
  for (const Segment& seg : q.segments) {
    const int n = std::max(1, static_cast<int>(seg.length_m() / local.resolution_m()));
    for (int k = 0; k <= n; ++k)
      q.surface.push_back(seg.start + (static_cast<double>(k) / n) * (seg.end - seg.start));
  }
  q.prior = prior;
  if (prior) q.prior_ref = prior->pose * q.ref;
  LocalizationResult scratch;
  const auto peaks = internal::AnglePeaks(g, q, o, &scratch);
  result->hypotheses += scratch.hypotheses;
  if (!peaks) return out;
  const int n = std::min<int>(o.field_angle_candidates, static_cast<int>(peaks->size()));
  for (int i = 0; i < n; ++i) {
    const internal::Peak& p = (*peaks)[static_cast<std::size_t>(i)];
    out.push_back({PoseLanding(q.ref, {p.x, p.y}, p.yaw), p.vote});
  }
  return out;
}

bool InWindow(const internal::SearchWindow& w, Point2 centre, const Pose2& T) {
  return Distance(T * centre, w.pose * centre) <= w.radius_m + 0.05 &&
         std::abs(AngleDifference(T.yaw_rad, w.pose.yaw_rad)) <= w.yaw_rad + DegToRad(0.5);
}

void DecideOnField(const LocalizerOptions& o, LocalizationResult* result) {
  LocalizationResult& r = *result;
  const Candidate& best = r.candidates.front();
  r.T_global_local = best.T_global_local;
  r.score = best.score;
  const double second = r.candidates.size() > 1 ? std::max(0.0, r.candidates[1].score) : 0.0;
  r.confidence = best.score > 0 ? std::clamp((best.score - second) / best.score, 0.0, 1.0) : 0;
  if (best.score < o.field_min_score) {
    r.status = LocalizationResult::kNotLocalized;
    r.reason = fmt::format("the best pose scores {:.2f} per local wall point (need {:.2f})",
                           best.score, o.field_min_score);
  } else if (r.confidence < o.field_margin) {
    r.status = LocalizationResult::kAmbiguous;
    r.reason =
        fmt::format("the next distinct pose scores {:.2f} against {:.2f} (margin {:.2f} < {:.2f})",
                    second, best.score, r.confidence, o.field_margin);
  } else {
    r.status = LocalizationResult::kLocalized;
  }
}

}  // namespace

LocalizerOptions PaperProfile() {
  LocalizerOptions o;
  o.profile = "paper";
  return o;
}

LocalizerOptions LikelihoodProfile() {
  LocalizerOptions o;
  o.profile = "likelihood";
  return o;
}

std::shared_ptr<MapMatcher::FieldState> MapMatcher::MakeFieldState() {
  return std::make_shared<FieldState>();
}

const MapMatcher::FieldState& MapMatcher::Field() const {
  std::call_once(field_->once, [this] {
    mapping::OccupancyGrid global(global_geometry_);
    global.mutable_cells() = global_cells_;
    field_->field = internal::BuildLikelihoodField(global);
    const LocalizerOptions& o = options_;
    field_->directions = internal::WallDirectionHistogram(global, kDirectionSigmaDeg);
    field_->grids = internal::BuildFieldSearchGrids(global, field_->field, o.field_search_cell_m,
                                                    o.field_search_sigma_m, o.field_free_cost,
                                                    o.field_search_levels);
  });
  return *field_;
}

void MapMatcher::Precompute() const {
  if (options_.profile != "paper") Field();
}

Expected<LocalizationResult> MapMatcher::MatchLikelihood(const mapping::OccupancyGrid& local,
                                                         const Prior* prior) const {
  const LocalizerOptions& o = options_;
  const FieldState& fs = Field();
  LocalizationResult result;
  result.global_angles = static_cast<int>(angles_.size());
  const internal::FieldPoints points = internal::SampleFieldPoints(
      local, o.field_wall_spacing_m, o.field_free_spacing_m, o.field_free_clearance_m);
  if (points.walls.size() < 10) {
    result.reason = "the local map has no walls";
    return result;
  }
  internal::SearchWindow window;
  if (prior) window = {prior->pose, prior->radius_m, prior->yaw_rad};
  const internal::SearchWindow* w = prior ? &window : nullptr;
  const internal::GlobalView g{segments_,      angles_,       index_origin_, index_cell_m_,
                               index_width_,   index_height_, index_,        global_geometry_,
                               wall_distance_, global_cells_, resolution_m_};
  const internal::FieldScoring scoring = Scoring(o, resolution_m_);
  const Point2 centre = Centroid(points.walls);
  std::vector<Candidate> refined;
  // Refined on a sparser copy of the points (the field's cost is per point), scored on all.
  const internal::FieldPoints sparse = internal::SampleFieldPoints(
      local, 2 * o.field_wall_spacing_m, 2 * o.field_free_spacing_m, o.field_free_clearance_m);
  auto add = [&](const Pose2& T0, double vote) {
    Candidate c;
    c.T_global_local = internal::RefineOnField(fs.field, sparse, T0, scoring);
    if (w && !InWindow(*w, centre, c.T_global_local)) return;
    c.angle_vote = vote;
    c.score = internal::FieldScore(fs.field, points, c.T_global_local, scoring);
    c.agreement = std::clamp(c.score, 0.0, 1.0);
    c.matched_fraction = c.agreement;
    refined.push_back(c);
  };
  for (const auto& [T, vote] : AnglePoses(g, local, w, o, &result)) add(T, vote);
  // The search looks for every pose that could beat the angle votes' best or make it
  // ambiguous: its floor is the acceptance level, or (1 - margin) of the best refined score,
  // loosened by field_search_slack for its coarser scores (whole cells, yaw steps).
  double best = 0;
  for (const Candidate& c : refined) best = std::max(best, c.score);
  const double floor_score =
      o.field_search_slack * std::max(o.field_min_score, (1 - o.field_margin) * best);
  const internal::FieldPoints coarse = internal::SampleFieldPoints(
      local, o.field_search_spacing_m, o.field_free_spacing_m, o.field_free_clearance_m);
  const std::vector<double> yaws = internal::AlignedYaws(
      internal::WallDirectionHistogram(local, kDirectionSigmaDeg), fs.directions,
      DegToRad(o.field_search_yaw_step_deg), o.field_yaw_filter);
  const std::vector<Pose2> searched = SearchPoses(fs.grids, coarse, w, yaws, floor_score, o);
  for (const Pose2& T : searched) add(T, 0.0);
  result.hypotheses += static_cast<std::int64_t>(refined.size());
  std::sort(refined.begin(), refined.end(),
            [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
  for (const Candidate& c : refined) {
    const Point2 pc = c.T_global_local * centre;
    const bool seen =
        std::any_of(result.candidates.begin(), result.candidates.end(), [&](const Candidate& k) {
          const Point2 pk = k.T_global_local * centre;
          return internal::SamePose(o, pc.x, pc.y, c.T_global_local.yaw_rad, pk.x, pk.y,
                                    k.T_global_local.yaw_rad);
        });
    if (!seen) result.candidates.push_back(c);
  }
  if (result.candidates.empty()) {
    result.reason =
        prior ? "no candidate within the search window" : "no pose explains the local walls";
    return result;
  }
  DecideOnField(o, &result);
  return result;
}

}  // namespace floornav::localization
