// The steps of MapMatcher::DoMatch (paper §5), each a function of the global map's
// precomputed data and one query's local data:
//   AnglePeaks (angle_hypotheses.cc)      step 3a, eq. 12: angle-pair votes, their maxima
//   CorrelativePeaks (map_matcher.cc)     step 3b: correlative search of small local maps
//   Verify (match_verification.cc)        step 4, eq. 13: segment matching, least-squares
//                                         refinement, scores
//   Decide (map_matcher.cc)               status and reason of the best candidates
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "floornav/core/geometry.h"
#include "floornav/localization/internal/correlative.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::localization::internal {

// The global map as MapMatcher precomputed it.
struct GlobalView {
  const std::vector<Segment>& segments;
  const std::vector<Angle>& angles;
  // Spatial index of the segments: cell -> segment ids.
  Point2 index_origin;
  double index_cell_m;
  int index_width, index_height;
  const std::vector<std::vector<int>>& index;
  // Cells: chamfer distance to the nearest wall cell (thirds of a cell) and states.
  const mapping::GridGeometry& geometry;
  const std::vector<std::uint8_t>& wall_distance;
  const std::vector<mapping::CellState>& cells;
  double resolution_m;
};

// The global map's correlative grids (step 3b) and, for the unconstrained search with the yaw
// prefilter, its length-weighted wall direction histogram (360 bins, else null).
struct CorrelativeView {
  const ScorePyramid& walls;
  const ScorePyramid& free;
  int x0, x1, y0, y1;  // cells the global map knows
  const std::vector<double>* histogram;
};

// MatchNear's search window.
struct SearchWindow {
  Pose2 pose;
  double radius_m;
  double yaw_rad;
};

// One local map, as the steps read it.
struct MatchQuery {
  std::vector<Segment> segments;        // local walls (local frame)
  std::vector<Angle> angles;            // local corners
  bool use_corr = false;                // searched correlatively instead of by angle votes
  Point2 ref;                           // the length-weighted centroid of the segments
  double total_length = 0;              // of the segments
  std::vector<Point2> surface;          // points along the local walls (every cell)
  const SearchWindow* prior = nullptr;  // MatchNear's window, else null
  Point2 prior_ref;                     // with a prior: where it puts ref
  // With use_corr: the local wall surface and free points relative to their centre.
  std::vector<Point2> corr_walls, corr_free;
  Point2 corr_centre;
};

// A pose maximum, stored as where ref lands, the yaw and the vote (density or score).
struct Peak {
  double x, y, yaw, vote;
};

// Same pose within the distinct_xy_m / distinct_yaw_deg of the options.
inline bool SamePose(const LocalizerOptions& o, double x1, double y1, double t1, double x2,
                     double y2, double t2) {
  return std::hypot(x1 - x2, y1 - y2) < o.distinct_xy_m &&
         std::abs(AngleDifference(t1, t2)) < DegToRad(o.distinct_yaw_deg);
}

// Step 3a (eq. 12): angle-pair hypotheses, their summed Gaussians, the distinct maxima. None
// when no hypothesis exists (result->reason says why).
std::optional<std::vector<Peak>> AnglePeaks(const GlobalView& g, const MatchQuery& q,
                                            const LocalizerOptions& o, LocalizationResult* result);
// Step 3b: the best poses of the local walls on the correlative grids. None when nothing is
// found (result->reason says why).
std::optional<std::vector<Peak>> CorrelativePeaks(const GlobalView& g, const CorrelativeView& c,
                                                  const MatchQuery& q, const LocalizerOptions& o,
                                                  LocalizationResult* result);
// The yaws the unconstrained correlative search tries.
std::vector<double> CorrelativeYaws(const MatchQuery& q, const std::vector<double>* histogram,
                                    const LocalizerOptions& o);
// Step 4 (eq. 13): each peak refined, scored and kept when inside the prior's window; best
// first, mutually distinct. `c` is needed with q.use_corr only.
std::vector<Candidate> Verify(const GlobalView& g, const CorrelativeView* c, const MatchQuery& q,
                              const LocalizerOptions& o, const std::vector<Peak>& peaks);
// Fraction of the local wall points that land on global walls under T, minus those in free
// space, in [0, 1].
double Agreement(const GlobalView& g, const MatchQuery& q, const Pose2& T);
// Score of a pose on the correlative grids, per local wall point (<= 1).
double CorrelativeScore(const GlobalView& g, const CorrelativeView& c, const MatchQuery& q,
                        const Pose2& T);
// Status, score, confidence and reason from result's candidates (best first, not empty).
void Decide(bool correlative, const LocalizerOptions& o, LocalizationResult* result);

}  // namespace floornav::localization::internal
