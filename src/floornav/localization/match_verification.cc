// Step 4 of map matching (paper eq. 13): at a peak's pose every local segment is matched to
// the best nearby global segment of similar direction; a few Gauss-Newton steps on the
// point-to-line distances of the matches refine the pose; the candidate is scored by the
// eq. 13 sum, the angle vote and the agreement of the local walls with the global map.
#include <algorithm>
#include <cmath>
#include <vector>

#include "floornav/localization/internal/match_steps.h"

namespace floornav::localization::internal {
namespace {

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

// The best global segment of a local segment (-1: none) and its eq. 13 term.
struct MatchTerm {
  int global = -1;
  double term = 0;
};

// The global segments with their spatial index (cell -> segment ids), and scratch to visit
// each once per local segment.
class SegmentMatcher {
 public:
  SegmentMatcher(const std::vector<Segment>& segments, const std::vector<std::vector<int>>& index,
                 Point2 origin, double cell_m, int width, int height, const LocalizerOptions& o)
      : segments_(segments),
        index_(index),
        origin_(origin),
        cell_m_(cell_m),
        width_(width),
        height_(height),
        o_(o),
        angle_thr_(DegToRad(o.segment_angle_threshold_deg)),
        stamp_(segments.size(), -1) {}

  // Best eq. 13 term per local segment under pose T.
  void MatchAll(const Pose2& T, const std::vector<Segment>& local, std::vector<MatchTerm>& terms) {
    terms.assign(local.size(), {});
    for (std::size_t i = 0; i < local.size(); ++i) {
      const Segment s = Transform(T, local[i]);
      Gather(s);
      terms[i] = Best(s);
    }
  }

 private:
  // The global segments indexed in the cells of s's bounding box, each once, into near_.
  void Gather(const Segment& s) {
    ++stamp_id_;
    near_.clear();
    const int x0 =
        static_cast<int>(std::floor((std::min(s.start.x, s.end.x) - origin_.x) / cell_m_));
    const int x1 =
        static_cast<int>(std::floor((std::max(s.start.x, s.end.x) - origin_.x) / cell_m_));
    const int y0 =
        static_cast<int>(std::floor((std::min(s.start.y, s.end.y) - origin_.y) / cell_m_));
    const int y1 =
        static_cast<int>(std::floor((std::max(s.start.y, s.end.y) - origin_.y) / cell_m_));
    for (int y = std::max(0, y0); y <= std::min(height_ - 1, y1); ++y) {
      for (int x = std::max(0, x0); x <= std::min(width_ - 1, x1); ++x) {
        for (int g : index_[static_cast<std::size_t>(y) * width_ + x]) {
          if (stamp_[g] == stamp_id_) continue;
          stamp_[g] = stamp_id_;
          near_.push_back(g);
        }
      }
    }
  }
  // The eq. 13 term of the best of near_ for the (transformed) local segment s.
  MatchTerm Best(const Segment& s) const {
    MatchTerm best;
    const double ls = s.length_m();
    const double dir = s.direction_rad();
    const Point2 c = s.centroid();
    for (int g : near_) {
      const Segment& gs = segments_[g];
      const double dth = std::abs(AngleDifference(gs.direction_rad(), dir));
      if (dth >= angle_thr_) continue;
      const double lg = gs.length_m();
      if (Distance(gs.centroid(), c) >= 0.5 * std::max(ls, lg)) continue;
      // Largest distance of the shorter segment's ends from the longer one's line.
      const double maxd = ls <= lg ? std::max(LineDistance(s.start, gs), LineDistance(s.end, gs))
                                   : std::max(LineDistance(gs.start, s), LineDistance(gs.end, s));
      if (maxd >= o_.segment_max_distance_m) continue;
      const double term = o_.K * std::exp(-RadToDeg(dth) / o_.K1_deg) * std::exp(-maxd / o_.K2_m);
      if (term > best.term) best = {g, term};
    }
    return best;
  }

  const std::vector<Segment>& segments_;
  const std::vector<std::vector<int>>& index_;
  Point2 origin_;
  double cell_m_;
  int width_, height_;
  const LocalizerOptions& o_;
  double angle_thr_;
  std::vector<int> stamp_;
  int stamp_id_ = 0;
  std::vector<int> near_;
};

double Det3(const double m[3][3]) {
  return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
         m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
         m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

// The solver of the refinement: A x = b (3 x 3) by Cramer's rule. False when A is singular or
// the solution is not finite.
bool Solve3(const double A[3][3], const double b[3], double x[3]) {
  const double det = Det3(A);
  if (!(std::abs(det) > 0)) return false;
  for (int k = 0; k < 3; ++k) {
    double M[3][3];
    for (int u = 0; u < 3; ++u)
      for (int v = 0; v < 3; ++v) M[u][v] = v == k ? b[u] : A[u][v];
    x[k] = Det3(M) / det;
  }
  return std::isfinite(x[0]) && std::isfinite(x[1]) && std::isfinite(x[2]);
}

// One Gauss-Newton step on the point-to-line distances of the matched local segments (three
// points each, weighted by length); rotation about the transformed reference point keeps the
// problem well conditioned. T is unchanged with fewer than two matches.
void RefineStep(const std::vector<Segment>& local, const std::vector<Segment>& global,
                const std::vector<MatchTerm>& terms, Point2 ref, Pose2& T) {
  double A[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  double bvec[3] = {0, 0, 0};
  const Point2 pivot = T * ref;
  int used = 0;
  for (std::size_t i = 0; i < local.size(); ++i) {
    if (terms[i].global < 0) continue;
    const Segment& gs = global[terms[i].global];
    const Point2 gd = gs.end - gs.start;
    const double glen = Norm(gd);
    if (glen <= 0) continue;
    const Point2 n{-gd.y / glen, gd.x / glen};
    const Segment s = Transform(T, local[i]);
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
  double sol[3];
  if (!Solve3(A, bvec, sol)) return;
  // New pose: rotate by sol[2] about pivot, then translate by (sol[0], sol[1]).
  const Pose2 delta_rot{pivot.x - (std::cos(sol[2]) * pivot.x - std::sin(sol[2]) * pivot.y),
                        pivot.y - (std::sin(sol[2]) * pivot.x + std::cos(sol[2]) * pivot.y),
                        sol[2]};
  const Pose2 delta{delta_rot.x + sol[0], delta_rot.y + sol[1], delta_rot.yaw_rad};
  T = delta * T;
  T.yaw_rad = NormalizeAngle(T.yaw_rad);
}

}  // namespace

std::vector<Candidate> Verify(const GlobalView& g, const CorrelativeView* corr, const MatchQuery& q,
                              const LocalizerOptions& o, const std::vector<Peak>& peaks) {
  const SearchWindow* prior = q.prior;
  const Point2 ref = q.ref;
  SegmentMatcher matcher(g.segments, g.index, g.index_origin, g.index_cell_m, g.index_width,
                         g.index_height, o);
  std::vector<Candidate> candidates;
  std::vector<MatchTerm> terms;
  for (const Peak& p : peaks) {
    const double c = std::cos(p.yaw), s = std::sin(p.yaw);
    Pose2 T{p.x - (c * ref.x - s * ref.y), p.y - (s * ref.x + c * ref.y), p.yaw};
    const Pose2 unrefined = T;
    for (int it = 0; it < o.refine_iterations; ++it) {
      matcher.MatchAll(T, q.segments, terms);
      RefineStep(q.segments, g.segments, terms, ref, T);
    }
    // A correlative pose is already on the 1-cell, 1-step lattice: refinement (unconstrained
    // along a corridor) is kept only when it stays near and scores no worse.
    if (q.use_corr &&
        (Distance(T * ref, unrefined * ref) > 2 * g.resolution_m ||
         std::abs(AngleDifference(T.yaw_rad, unrefined.yaw_rad)) >
             DegToRad(2 * o.correlative_yaw_step_deg) ||
         CorrelativeScore(g, *corr, q, T) < CorrelativeScore(g, *corr, q, unrefined))) {
      T = unrefined;
    }
    matcher.MatchAll(T, q.segments, terms);
    Candidate cand;
    cand.T_global_local = T;
    cand.angle_vote = p.vote;
    double matched_len = 0;
    for (std::size_t i = 0; i < q.segments.size(); ++i) {
      cand.segment_score += terms[i].term;
      if (terms[i].global >= 0) matched_len += q.segments[i].length_m();
    }
    cand.matched_fraction = matched_len / q.total_length;
    cand.agreement = Agreement(g, q, T);
    cand.score = q.use_corr ? CorrelativeScore(g, *corr, q, T)
                            : (cand.angle_vote + cand.segment_score) * cand.agreement;
    if (prior) {
      const Point2 landed = T * ref;
      if (Distance(landed, q.prior_ref) > prior->radius_m ||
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
      if (SamePose(o, pc.x, pc.y, cand.T_global_local.yaw_rad, pk.x, pk.y,
                   kept.T_global_local.yaw_rad)) {
        dup = true;
        break;
      }
    }
    if (!dup) distinct.push_back(cand);
  }
  return distinct;
}

}  // namespace floornav::localization::internal
