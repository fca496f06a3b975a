// Self-localization by map matching (paper §5, DESIGN §6): where does a local map, built from
// scratch, sit in the global map?
//
//   1. Vectorize: the edge of the free space where it meets walls (non-free cells within
//      wall_reach_m of an occupied cell) is traced as chains of cell edges (free space
//      always on the LEFT of the walking direction), cut into straight
//      segments by split-and-merge with a fit tolerance in metres; short segments are dropped.
//   2. Angles: a segment whose end lies within join_distance_m of the start of another one
//      forms an angle with it. Conventions (so the paper's "90 or 180 degrees" comes out):
//        amplitude_deg   the opening of the wedge of FREE space between the two walls, in
//                        [0, 360]: an inside room corner is 90, two collinear pieces of one
//                        wall (or the two jambs of a door) 180, an outside corner of a pillar
//                        or a wall end 270, the tip of a thin wall ~360.
//        orientation_rad the direction of the wedge's bisector, pointing into the free space.
//        vertex          where the two walls' lines cross (the middle of the gap between the
//                        two ends when the walls are nearly parallel).
//   3. Voting: every local angle against every global angle gives a pose hypothesis
//      (yaw = global orientation - local orientation; the vertices then fix the translation)
//      with the eq. 12 weight 10 * exp(-|amp1 - amp2| / 180). A Gaussian of that height sits on
//      each hypothesis in (x, y, yaw); their sum is evaluated at the hypotheses themselves
//      (binned, so the cost is linear in the number of hypotheses) and its highest, mutually
//      distinct maxima are the candidates (the densest prescreen_hypotheses are first
//      re-ranked by a quick check of a few local wall points against the global walls).
//   4. Verification: each candidate is refined (least squares on the matched segments) and
//      scored by segment matching: a local segment matches a global one when their directions
//      differ by less than segment_angle_threshold_deg, their centroids are closer than half
//      the longer segment and their largest distance is below segment_max_distance_m; each
//      local segment adds K * exp(-|d_angle| / K1) * exp(-max_distance / K2) (eq. 13) for its
//      best match. score = (angle_vote + segment_score) * agreement, where agreement checks
//      the local walls point by point against the global map's cells (on a global wall: +1,
//      in global free space: -1); the best candidate wins.
//   5. Confidence = (score - runner-up score) / score, runner-up being the best candidate that
//      is a genuinely different pose. Small margin -> kAmbiguous (e.g. a long symmetric
//      corridor); too little of the local walls explained (matched_fraction, agreement), or
//      no corners -> kNotLocalized.
//
// Profiles (LocalizerOptions::profile). "paper" (the default) is steps 1-5 above, exactly.
// "likelihood" works on any occupancy map, straight walls or not (likelihood_match.cc):
//   a. Hypotheses: the angle votes' best maxima (steps 1-3 above; none when a map lacks
//      corners) and a multi-resolution branch-and-bound correlative search (Olson 2009; the
//      max-pooled grids of Cartographer's FastCorrelativeScanMatcher2D) over the whole map and
//      every heading whose wall directions line up (gradient histograms, not segments).
//   b. Each hypothesis is refined by a pattern search on the global map's likelihood field
//      (Euclidean distance to the nearest occupied cell) and scored over all local wall cells,
//      resampled as points in metres (so the two maps may have any resolutions): the mean of
//      exp(-d^2 / 2 sigma^2) minus a cost per local free point on a global wall. Unknown space
//      is unknown: it neither helps nor costs.
//   c. The best pose is localized when its score reaches field_min_score and beats the next
//      distinct pose by field_margin (relative); otherwise ambiguous, with the candidates.
//   The field and the search grids are built once per MapMatcher (Precompute, or the first
//   Match) and shared by its copies.
//
// Frames: T_global_local maps points of the local map's frame into the global map's frame
// (p_global = T_global_local * p_local). Maps may have different resolutions (each is
// vectorized in metres); a resolution ratio above max_resolution_ratio is refused.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/localization/internal/correlative.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::localization {

struct LocalizerOptions {
  // "paper" (default): the paper's method alone (§5, eq. 12 and 13, steps 1-5 below).
  // "likelihood": hypotheses from the angle votes AND a branch-and-bound correlative search
  // over the whole map, verified, refined and ranked on a likelihood field (any occupancy map).
  // It wins on the validation map windows (docs/localization.md) but the navigator's
  // relocalization has not been measured with it yet, so it is not the default.
  std::string profile = "paper";
  // --- Vectorization ---
  double fit_tolerance_m = 0.08;       // split-and-merge: max point-to-segment distance
  double min_segment_length_m = 0.35;  // shorter segments are dropped
  double wall_reach_m = 0.1;           // a non-free cell this close to an occupied one is wall
  // --- Angles ---
  double join_distance_m = 0.6;  // the paper's user parameter: max end-to-start gap
  // --- Voting (eq. 12) ---
  double vote_height = 10.0;                 // the 10 of eq. 12
  double amplitude_scale_deg = 180.0;        // the 180 of eq. 12
  double max_amplitude_difference_deg = 60;  // pairs worse than this cast no vote (360 = all)
  double sigma_xy_m = 0.25;                  // Gaussian width in x and y
  double sigma_theta_deg = 4.0;              // Gaussian width in yaw
  int top_candidates = 40;                   // maxima of the vote surface that get verified
  int prescreen_hypotheses = 2000;  // densest hypotheses re-ranked by a quick wall check (0 = off)
  double distinct_xy_m = 0.6;       // two poses closer than this ...
  double distinct_yaw_deg = 8.0;    // ... and this are the same candidate
  // --- Verification (eq. 13) ---
  double segment_angle_threshold_deg = 10.0;  // max direction difference of matched segments
  double segment_max_distance_m = 0.25;       // max distance of matched segments
  double K = 10.0;                            // eq. 13 height
  double K1_deg = 10.0;                       // eq. 13 angle scale
  double K2_m = 0.1;                          // eq. 13 distance scale
  int refine_iterations = 6;                  // least-squares refinement passes (0 = none)
  // --- Decision ---
  double ambiguity_margin = 0.2;      // confidence below this -> kAmbiguous
  double min_matched_fraction = 0.4;  // fraction of local wall length matched for a pose
  double min_agreement = 0.7;         // best candidate's agreement needed for a pose
  int min_local_angles = 2;           // fewer local angles -> kNotLocalized
  // --- Correlative search (step 3b; for small local maps with few corners) ---
  int correlative_below_angles = 0;  // local maps with fewer angles use it (0 = never) ...
  double correlative_max_wall_length_m = 15.0;  // ... and at most this much wall
  double correlative_yaw_step_deg = 1.0;        // rotations tried
  // Rotations whose wall-direction agreement is below this fraction of the best are skipped
  // (0 = try every rotation); the global directions are smoothed by the sigma.
  double correlative_yaw_filter = 0.2;
  double correlative_yaw_filter_sigma_deg = 4.0;
  double correlative_sigma_m = 0.07;              // a wall point scores exp(-d^2 / 2 sigma^2) ...
  double correlative_free_penalty = 1.27;         // ... or -this in global free space (d > 0.3 m)
  double correlative_unknown_score = 0.0;         // ... or this in global unknown space
  double correlative_free_unknown_score = 0.0;    // a local free point in global unknown space
  double correlative_see_through_penalty = 1.27;  // a local free point on a global obstacle
  double correlative_see_through_reach_m = 0.1;   // "on a global obstacle": this close to a wall
  double correlative_free_clearance_m = 0.3;      // local free points this far from walls
  double correlative_point_spacing_m = 0.1;       // wall points thinned to one per square
  bool correlative_wall_points_from_segments = false;  // along the segments; false: wall cells
  double correlative_free_spacing_m = 0.2;             // free points thinned to one per square
  double correlative_min_score = 0.45;  // best pose's score per wall point needed for a pose
  int correlative_keep = 4;             // distinct poses kept (the runner-up among them)
  int correlative_levels = 5;           // branch-and-bound levels (top block 2^(levels-1) cells)
  double max_resolution_ratio = 4.0;    // larger ratio of the two maps' cell sizes is refused
  // --- Likelihood profile (see likelihood_match.cc) ---
  double field_sigma_m = 0.1;              // a local wall point scores exp(-d^2 / 2 sigma^2)
  double field_free_cost = 0.5;            // a local free point on a global wall costs this
  double field_wall_spacing_m = 0.05;      // local wall cells resampled to one point per square
  double field_free_spacing_m = 0.2;       // local free cells resampled likewise
  double field_free_clearance_m = 0.2;     // local free points at least this far from walls
  double field_search_spacing_m = 0.25;    // wall points of the branch-and-bound search
  double field_search_cell_m = 0.1;        // its cells (a whole number of global cells)
  double field_search_sigma_m = 0.15;      // its score width (yaw steps of the search blur)
  double field_search_yaw_step_deg = 2.0;  // rotations tried by the search
  int field_search_levels = 7;             // top block 2^(levels-1) search cells
  int field_search_keep = 2;               // distinct poses the search returns
  double field_search_slack = 0.85;        // its score floor relative to the field's
  // Rotations whose wall-direction alignment (gradient histograms, any map) is below this
  // fraction of the best one's are not searched (0 = every rotation).
  double field_yaw_filter = 0.9;
  int field_angle_candidates = 12;  // best angle-vote maxima refined
  double field_min_score = 0.5;     // best pose's score per wall point needed for a pose
  double field_margin = 0.05;       // (best - next distinct) / best below -> ambiguous
};

template <class V>
void VisitFields(LocalizerOptions& o, V& v) {
  v("fit_tolerance_m", o.fit_tolerance_m);
  v("min_segment_length_m", o.min_segment_length_m);
  v("wall_reach_m", o.wall_reach_m);
  v("join_distance_m", o.join_distance_m);
  v("vote_height", o.vote_height);
  v("amplitude_scale_deg", o.amplitude_scale_deg);
  v("max_amplitude_difference_deg", o.max_amplitude_difference_deg);
  v("sigma_xy_m", o.sigma_xy_m);
  v("sigma_theta_deg", o.sigma_theta_deg);
  v("top_candidates", o.top_candidates);
  v("prescreen_hypotheses", o.prescreen_hypotheses);
  v("distinct_xy_m", o.distinct_xy_m);
  v("distinct_yaw_deg", o.distinct_yaw_deg);
  v("segment_angle_threshold_deg", o.segment_angle_threshold_deg);
  v("segment_max_distance_m", o.segment_max_distance_m);
  v("K", o.K);
  v("K1_deg", o.K1_deg);
  v("K2_m", o.K2_m);
  v("refine_iterations", o.refine_iterations);
  v("ambiguity_margin", o.ambiguity_margin);
  v("min_matched_fraction", o.min_matched_fraction);
  v("min_agreement", o.min_agreement);
  v("min_local_angles", o.min_local_angles);
  v("correlative_below_angles", o.correlative_below_angles);
  v("correlative_max_wall_length_m", o.correlative_max_wall_length_m);
  v("correlative_yaw_step_deg", o.correlative_yaw_step_deg);
  v("correlative_yaw_filter", o.correlative_yaw_filter);
  v("correlative_yaw_filter_sigma_deg", o.correlative_yaw_filter_sigma_deg);
  v("correlative_sigma_m", o.correlative_sigma_m);
  v("correlative_free_penalty", o.correlative_free_penalty);
  v("correlative_unknown_score", o.correlative_unknown_score);
  v("correlative_free_unknown_score", o.correlative_free_unknown_score);
  v("correlative_see_through_penalty", o.correlative_see_through_penalty);
  v("correlative_see_through_reach_m", o.correlative_see_through_reach_m);
  v("correlative_free_clearance_m", o.correlative_free_clearance_m);
  v("correlative_point_spacing_m", o.correlative_point_spacing_m);
  v("correlative_wall_points_from_segments", o.correlative_wall_points_from_segments);
  v("correlative_free_spacing_m", o.correlative_free_spacing_m);
  v("correlative_min_score", o.correlative_min_score);
  v("correlative_keep", o.correlative_keep);
  v("correlative_levels", o.correlative_levels);
  v("max_resolution_ratio", o.max_resolution_ratio);
  v("profile", o.profile);
  v("field_sigma_m", o.field_sigma_m);
  v("field_free_cost", o.field_free_cost);
  v("field_wall_spacing_m", o.field_wall_spacing_m);
  v("field_free_spacing_m", o.field_free_spacing_m);
  v("field_free_clearance_m", o.field_free_clearance_m);
  v("field_search_spacing_m", o.field_search_spacing_m);
  v("field_search_cell_m", o.field_search_cell_m);
  v("field_search_sigma_m", o.field_search_sigma_m);
  v("field_search_yaw_step_deg", o.field_search_yaw_step_deg);
  v("field_search_levels", o.field_search_levels);
  v("field_search_keep", o.field_search_keep);
  v("field_search_slack", o.field_search_slack);
  v("field_yaw_filter", o.field_yaw_filter);
  v("field_angle_candidates", o.field_angle_candidates);
  v("field_min_score", o.field_min_score);
  v("field_margin", o.field_margin);
}

// The options of the paper's method alone (profile "paper"), everything else at its default.
LocalizerOptions PaperProfile();
// The options of the likelihood-field profile, everything else at its default.
LocalizerOptions LikelihoodProfile();

Expected<void> Validate(const LocalizerOptions& o);

// A straight piece of wall; free space lies on the left when walking from start to end.
struct Segment {
  Point2 start;
  Point2 end;
  int chain = 0;  // index of the boundary chain it was cut from

  double length_m() const { return Distance(start, end); }
  Point2 centroid() const { return 0.5 * (start + end); }
  double direction_rad() const { return std::atan2(end.y - start.y, end.x - start.x); }
};

// Two walls meeting (see the conventions at the top of this file).
struct Angle {
  Point2 vertex;
  double orientation_rad = 0.0;  // bisector of the free wedge, pointing into free space
  double amplitude_deg = 0.0;    // opening of the free wedge, [0, 360]
  int first = -1;                // segment arriving at the vertex
  int second = -1;               // segment leaving it
};

// Split-and-merge (Douglas-Peucker split, then merging neighbours whose union still fits one
// chord within `tolerance`): the indices of the break points of an open polyline, first and
// last included (empty for fewer than 2 points). Used by Vectorize and by the navigator's
// wall-heading reference.
std::vector<int> SplitAndMerge(const std::vector<Point2>& pts, double tolerance);

// Total-least-squares line through pts[first..last]; returns the segment spanned by the
// projections of the two end points, directed from pts[first] towards pts[last].
Segment FitSegment(const std::vector<Point2>& pts, int first, int last);

// Map -> wall segments (map-frame metres). Empty for a map without occupied/free boundaries.
std::vector<Segment> Vectorize(const mapping::OccupancyGrid& grid, const LocalizerOptions& options);
std::vector<Angle> ExtractAngles(const std::vector<Segment>& segments,
                                 const LocalizerOptions& options);

struct Candidate {
  Pose2 T_global_local;
  double angle_vote = 0.0;        // value of the summed Gaussians at the (unrefined) maximum
  double segment_score = 0.0;     // eq. 13 sum over the local segments
  double score = 0.0;             // angle_vote + segment_score
  double matched_fraction = 0.0;  // local wall length with a matching global segment / total
  // Agreement in [0, 1]: points along the local walls that land on global walls, minus those
  // that land in global free space, per point.
  double agreement = 0.0;
};

struct LocalizationResult {
  enum Status { kLocalized, kAmbiguous, kNotLocalized };

  Pose2 T_global_local;   // the best candidate (meaningful unless kNotLocalized)
  double score = 0.0;     // best candidate's score
  double confidence = 0;  // (best - runner-up) / best, in [0, 1]
  Status status = kNotLocalized;
  std::vector<Candidate> candidates;  // verified, best first, mutually distinct poses
  std::string reason;                 // why kAmbiguous / kNotLocalized, for people
  // Sizes, for reports and benchmarks.
  int local_segments = 0;
  int local_angles = 0;
  double local_wall_length_m = 0;  // total length of the local segments
  int global_angles = 0;
  std::int64_t hypotheses = 0;
};

const char* ToString(LocalizationResult::Status status);

// Precomputes the global map's segments and angles (and a spatial index) once; Match is const
// and may be called from several threads.
class MapMatcher {
 public:
  MapMatcher(const mapping::OccupancyGrid& global, LocalizerOptions options);

  // Pose of the local map's frame in the global map, searched everywhere. Errors only for
  // unusable input (kInvalidArgument: empty or invalid grid; kUnsupported: resolution ratio);
  // "no corners" or "no good match" are results with status kNotLocalized.
  Expected<LocalizationResult> Match(const mapping::OccupancyGrid& local) const;

  // For navigation: the local map is built in the odom frame along the recent path, the prior
  // is the current map->odom estimate; only hypotheses within search_radius_m and
  // search_yaw_rad of it are considered. The result's T_global_local is the corrected
  // T_map_odom (odometry itself is never teleported).
  Expected<LocalizationResult> MatchNear(const mapping::OccupancyGrid& local,
                                         const Pose2& prior_T_global_local, double search_radius_m,
                                         double search_yaw_rad) const;

  const std::vector<Segment>& global_segments() const { return segments_; }
  const std::vector<Angle>& global_angles() const { return angles_; }
  const LocalizerOptions& options() const { return options_; }

  // Builds the likelihood profile's precomputation (distance field, branch-and-bound max-grids)
  // now instead of at the first Match; a no-op for the paper profile or when already built.
  void Precompute() const;

 private:
  struct Prior {
    Pose2 pose;
    double radius_m;
    double yaw_rad;
  };
  Expected<LocalizationResult> DoMatch(const mapping::OccupancyGrid& local,
                                       const Prior* prior) const;
  struct CorrelativePoints {
    std::vector<Point2> walls;  // relative to centre
    std::vector<Point2> free;   // relative to centre
    Point2 centre;              // local frame
  };
  CorrelativePoints CorrelativeLocalPoints(const mapping::OccupancyGrid& local,
                                           const std::vector<Segment>& segments) const;
  struct CorrelativeGrids {
    internal::ScorePyramid walls;
    internal::ScorePyramid free;
    int x0 = 0, x1 = -1, y0 = 0, y1 = -1;  // cells the global map knows
  };
  struct CorrelativeState {
    std::once_flag once;
    CorrelativeGrids grids;
    std::once_flag histogram_once;
    std::vector<double> histogram;
  };
  const CorrelativeGrids& Pyramids() const;
  const std::vector<double>& GlobalDirectionHistogram() const;

  LocalizerOptions options_;
  double resolution_m_ = 0.0;
  std::vector<Segment> segments_;
  std::vector<Angle> angles_;
  // Spatial index of global segments: cell -> segment ids.
  Point2 index_origin_;
  double index_cell_m_ = 1.0;
  int index_width_ = 0;
  int index_height_ = 0;
  std::vector<std::vector<int>> index_;
  // Global cells: chamfer distance to the nearest wall cell (thirds of a cell) and states.
  mapping::GridGeometry global_geometry_;
  std::vector<std::uint8_t> wall_distance_;
  std::vector<mapping::CellState> global_cells_;
  std::shared_ptr<CorrelativeState> corr_;  // lazily built grids (shared by copies)
  struct FieldState;
  static std::shared_ptr<FieldState> MakeFieldState();
  const FieldState& Field() const;
  Expected<LocalizationResult> MatchLikelihood(const mapping::OccupancyGrid& local,
                                               const Prior* prior) const;
  std::shared_ptr<FieldState> field_;  // likelihood profile, built once (shared by copies)
};

}  // namespace floornav::localization
