// Phase 2 of the calibration (paper §2, eq. 9-11): the floor-to-robot transform from views of
// the square at several odometry poses. Phase 1 (the floor homography) is calibration.cc.
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "floornav/camera/calibration.h"
#include "floornav/camera/internal/least_squares.h"
#include "floornav/core/check.h"

namespace floornav::camera {

using internal::FitRigid;
using internal::LevenbergMarquardt;
using internal::LmOptions;

namespace {

struct Phase2Problem {
  const std::vector<RobotView>& views;
  const std::vector<std::vector<int>>& symmetries;

  // Odom-frame points of view i under T.
  void Points(const Pose2& T, std::size_t i, std::vector<Point2>& out) const {
    const Pose2 T_odom_floor = views[i].T_odom_base * T;
    out.resize(views[i].points_floor.size());
    for (std::size_t j = 0; j < out.size(); ++j) out[j] = T_odom_floor * views[i].points_floor[j];
  }

  // Per view the symmetry that best matches view 0, then the spread cost.
  double Cost(const Pose2& T, std::vector<int>* chosen = nullptr) const {
    std::vector<Point2> ref, w;
    Points(T, 0, ref);
    const std::size_t n = ref.size();
    std::vector<Point2> sum(ref);
    std::vector<std::vector<Point2>> matched(views.size());
    matched[0] = ref;
    if (chosen) chosen->assign(views.size(), 0);
    for (std::size_t i = 1; i < views.size(); ++i) {
      Points(T, i, w);
      double best = std::numeric_limits<double>::infinity();
      int best_s = 0;
      for (std::size_t s = 0; s < symmetries.size(); ++s) {
        double d = 0;
        for (std::size_t j = 0; j < n; ++j) d += SquaredNorm(w[symmetries[s][j]] - ref[j]);
        if (d < best) {
          best = d;
          best_s = static_cast<int>(s);
        }
      }
      if (chosen) (*chosen)[i] = best_s;
      matched[i].resize(n);
      for (std::size_t j = 0; j < n; ++j) matched[i][j] = w[symmetries[best_s][j]];
    }
    double cost = 0;
    for (std::size_t j = 0; j < n; ++j) {
      Point2 mean;
      for (std::size_t i = 0; i < views.size(); ++i) mean += matched[i][j];
      mean = mean / static_cast<double>(views.size());
      for (std::size_t i = 0; i < views.size(); ++i) cost += SquaredNorm(matched[i][j] - mean);
    }
    return cost;
  }

  Eigen::VectorXd Residuals(const Pose2& T, const std::vector<int>& chosen) const {
    const std::size_t n = views[0].points_floor.size();
    std::vector<std::vector<Point2>> matched(views.size());
    std::vector<Point2> w;
    for (std::size_t i = 0; i < views.size(); ++i) {
      Points(T, i, w);
      matched[i].resize(n);
      for (std::size_t j = 0; j < n; ++j) matched[i][j] = w[symmetries[chosen[i]][j]];
    }
    Eigen::VectorXd r(static_cast<int>(2 * n * views.size()));
    int k = 0;
    for (std::size_t j = 0; j < n; ++j) {
      Point2 mean;
      for (std::size_t i = 0; i < views.size(); ++i) mean += matched[i][j];
      mean = mean / static_cast<double>(views.size());
      for (std::size_t i = 0; i < views.size(); ++i) {
        r[k++] = matched[i][j].x - mean.x;
        r[k++] = matched[i][j].y - mean.y;
      }
    }
    return r;
  }
};

struct Cell {
  double cost;
  Eigen::Vector3d centre;
};

Pose2 Rotation(double yaw) { return Pose2{0, 0, yaw}; }

// The views' poses as phase 2 models them: odometry, with each view's heading corrected by
// correction[i] (rad, relative to view 0; 0 for view 0) and each step between consecutive
// views scaled by 1 + scale[i]. Odometry integrated a step along its own heading, which was
// off by the correction: the step is turned by the correction at mid-motion. With all
// corrections and scales zero the poses are the odometry's.
std::vector<RobotView> ModelPoses(const std::vector<RobotView>& odom,
                                  const std::vector<double>& correction,
                                  const std::vector<double>& scale) {
  std::vector<RobotView> out = odom;
  const double yaw0 = odom[0].T_odom_base.yaw_rad;
  for (std::size_t i = 1; i < odom.size(); ++i) {
    const Pose2& a = odom[i - 1].T_odom_base;
    const Pose2& c = odom[i].T_odom_base;
    const double mid = correction[i - 1] + 0.5 * AngleDifference(correction[i], correction[i - 1]);
    const Point2 step = Rotation(mid) * ((1 + scale[i]) * (c.translation() - a.translation()));
    const Point2 start = out[i - 1].T_odom_base.translation();
    out[i].T_odom_base =
        Pose2{start.x + step.x, start.y + step.y,
              NormalizeAngle(yaw0 + AngleDifference(c.yaw_rad, yaw0) + correction[i])};
  }
  return out;
}

// Each view's heading relative to view 0 as the camera sees it (the target lies still, so its
// rotation in F is minus the robot's), as a correction to odometry's.
Expected<std::vector<double>> CameraHeadingCorrections(const std::vector<RobotView>& views,
                                                       const std::vector<std::vector<int>>& syms,
                                                       const Phase2Options& options) {
  const std::size_t n = views[0].points_floor.size();
  std::vector<double> correction(views.size(), 0.0);
  const double yaw0 = views[0].T_odom_base.yaw_rad;
  std::vector<Point2> b(n);
  for (std::size_t i = 1; i < views.size(); ++i) {
    const double odom_turn = AngleDifference(views[i].T_odom_base.yaw_rad, yaw0);
    // The target's symmetries allow several turns; odometry picks the one it agrees with.
    double best = std::numeric_limits<double>::infinity(), camera_turn = odom_turn;
    for (const auto& sym : syms) {
      for (std::size_t j = 0; j < n; ++j) b[j] = views[i].points_floor[sym[j]];
      const double turn = -FitRigid(views[0].points_floor, b).yaw_rad;
      const double d = std::abs(AngleDifference(turn, odom_turn));
      if (d < best) {
        best = d;
        camera_turn = turn;
      }
    }
    if (RadToDeg(best) > options.max_heading_disagreement_deg) {
      return MakeError(ErrorCode::kIllPosed,
                       "view {}: the camera sees the robot turned {:.1f} deg since view 0, "
                       "odometry says {:.1f} deg: did the target move between views?",
                       i, RadToDeg(camera_turn), RadToDeg(odom_turn));
    }
    correction[i] = AngleDifference(camera_turn, odom_turn);
  }
  return correction;
}

// One fit on the views listed in `kept`: the paper's cell search, then the least-squares
// polish (with the step lengths as parameters when asked), sigmas and spreads.
struct Phase2Fit {
  Phase2Result result;
  std::vector<double> correction;
  std::vector<double> scale;
};

Expected<Phase2Fit> SolvePhase2(const std::vector<RobotView>& odom,
                                const std::vector<std::vector<int>>& syms,
                                const Phase2Options& options, const std::vector<int>& kept,
                                const std::vector<double>& correction0,
                                const std::optional<Pose2>& start = std::nullopt) {
  const std::size_t n = odom[0].points_floor.size();
  const std::size_t nv_all = odom.size();
  auto subset = [&](const std::vector<RobotView>& all) {
    std::vector<RobotView> out;
    for (int i : kept) out.push_back(all[i]);
    return out;
  };
  const std::vector<double> zero(nv_all, 0.0);
  const std::vector<RobotView> initial = subset(ModelPoses(odom, correction0, zero));
  Phase2Fit out;
  Phase2Result& result = out.result;
  const Phase2Problem problem{initial, syms};
  auto to_pose = [](const Eigen::Vector3d& c) { return Pose2{c[1], c[2], c[0]}; };
  // The paper's cell search: evaluate every cell centre, refine around the best cells.
  const int m = options.cells_per_axis;
  const Eigen::Vector3d full_half(kPi, options.max_offset_m, options.max_offset_m);
  auto grid = [&](const Eigen::Vector3d& centre, const Eigen::Vector3d& half) {
    std::vector<Cell> cells;
    cells.reserve(m * m * m);
    const Eigen::Vector3d size = 2 * half / m;
    for (int a = 0; a < m; ++a) {
      for (int b = 0; b < m; ++b) {
        for (int c = 0; c < m; ++c) {
          const Eigen::Vector3d p =
              centre - half +
              Eigen::Vector3d((a + 0.5) * size[0], (b + 0.5) * size[1], (c + 0.5) * size[2]);
          cells.push_back({problem.Cost(to_pose(p)), p});
        }
      }
    }
    return cells;
  };
  Cell best{std::numeric_limits<double>::infinity(), Eigen::Vector3d::Zero()};
  if (start) best.centre = Eigen::Vector3d(start->yaw_rad, start->x, start->y);
  std::vector<Cell> coarse;
  if (!start) coarse = grid(Eigen::Vector3d::Zero(), full_half);
  const int branches =
      start ? 0 : std::min<int>(options.search_branches, static_cast<int>(coarse.size()));
  std::partial_sort(coarse.begin(), coarse.begin() + branches, coarse.end(),
                    [](const Cell& a, const Cell& b) { return a.cost < b.cost; });
  for (int br = 0; br < branches; ++br) {
    Cell cell = coarse[br];
    Eigen::Vector3d half = full_half / m;  // half size of one cell
    for (int level = 1; level < options.search_levels; ++level) {
      half *= 1.5;  // the best cell and half of each neighbour
      const std::vector<Cell> cells = grid(cell.centre, half);
      const auto it = std::min_element(
          cells.begin(), cells.end(), [](const Cell& a, const Cell& b) { return a.cost < b.cost; });
      if (it->cost <= cell.cost) cell = *it;
      half /= m;
    }
    if (cell.cost < best.cost) best = cell;
  }
  Pose2 T = to_pose(best.centre);
  T.yaw_rad = NormalizeAngle(T.yaw_rad);
  std::vector<int> chosen;
  problem.Cost(T, &chosen);

  // The polish's parameters: alpha, dx, dy, and (refine_step_lengths) the length of every
  // step that moved, odometry's distance error as its prior.
  const double point_sigma = options.point_sigma_mm / 1000.0;
  std::vector<double> length_weight(nv_all, 0.0);
  std::vector<int> moves;
  if (options.refine_step_lengths) {
    for (std::size_t i = 1; i < nv_all; ++i) {
      const double dist =
          Distance(odom[i - 1].T_odom_base.translation(), odom[i].T_odom_base.translation());
      if (dist > 0.01) {
        const double sd =
            std::max(1e-4, options.odometry_distance_sigma_m_per_sqrt_m * std::sqrt(dist));
        length_weight[i] = point_sigma * dist / sd;  // per unit of scale
        moves.push_back(static_cast<int>(i));
      }
    }
  }
  const int n_s = static_cast<int>(moves.size());
  auto unpack = [&](const Eigen::VectorXd& x) {
    std::vector<double> sc(nv_all, 0.0);
    for (int k = 0; k < n_s; ++k) sc[moves[k]] = x[3 + k];
    return sc;
  };
  auto residuals = [&](const Eigen::VectorXd& x) {
    const Pose2 Tx{x[1], x[2], x[0]};
    if (n_s == 0) return problem.Residuals(Tx, chosen);
    const std::vector<double> sc = unpack(x);
    const std::vector<RobotView> posed = subset(ModelPoses(odom, correction0, sc));
    const Phase2Problem p{posed, syms};
    const Eigen::VectorXd r = p.Residuals(Tx, chosen);
    Eigen::VectorXd all(r.size() + n_s);
    all.head(r.size()) = r;
    for (int k = 0; k < n_s; ++k) all[r.size() + k] = length_weight[moves[k]] * sc[moves[k]];
    return all;
  };
  Eigen::VectorXd x = Eigen::VectorXd::Zero(3 + n_s);
  x[0] = T.yaw_rad;
  x[1] = T.x;
  x[2] = T.y;
  internal::LmOptions lm;
  lm.step = 1e-7;
  auto fit = internal::LevenbergMarquardt(residuals, x, lm);
  Eigen::VectorXd xf = x;
  if (options.polish && fit.final_cost <= fit.initial_cost + 1e-18 && fit.x.allFinite()) xf = fit.x;
  T = Pose2{xf[1], xf[2], NormalizeAngle(xf[0])};
  out.correction = correction0;
  out.scale = unpack(xf);
  const Eigen::MatrixXd J = internal::NumericJacobian(residuals, xf, lm.step);
  const Eigen::MatrixXd JtJ = J.transpose() * J;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(JtJ);
  if (!(eig.eigenvalues()(0) > 1e-10 * std::max(eig.eigenvalues()(JtJ.rows() - 1), 1e-300))) {
    return MakeError(ErrorCode::kIllPosed,
                     "the views do not determine alpha, dx and dy (degenerate geometry): take "
                     "views from more varied positions and headings");
  }
  const Eigen::VectorXd r_all = residuals(xf);
  const double dof = std::max<double>(1, r_all.size() - JtJ.rows() - 2.0 * n);
  const Eigen::MatrixXd cov = (r_all.squaredNorm() / dof) * JtJ.inverse();
  result.alpha_sigma_deg = RadToDeg(std::sqrt(std::max(0.0, cov(0, 0))));
  result.dx_sigma_mm = 1000 * std::sqrt(std::max(0.0, cov(1, 1)));
  result.dy_sigma_mm = 1000 * std::sqrt(std::max(0.0, cov(2, 2)));
  result.T_base_floor = T;

  // Spread per target point and per view, on the final poses.
  const std::vector<RobotView> posed = subset(ModelPoses(odom, out.correction, out.scale));
  const Phase2Problem final_problem{posed, syms};
  const Eigen::VectorXd r = final_problem.Residuals(T, chosen);
  const std::size_t nv = posed.size();
  result.point_spread_mm.assign(n, 0);
  std::vector<double> view_ss(nv, 0.0);
  double ss = 0;
  for (std::size_t j = 0; j < n; ++j) {
    double pss = 0;
    for (std::size_t i = 0; i < nv; ++i) {
      const double dx = r[2 * (j * nv + i)], dy = r[2 * (j * nv + i) + 1];
      const double d2 = dx * dx + dy * dy;
      pss += d2;
      view_ss[i] += d2;
      result.spread_max_mm = std::max(result.spread_max_mm, 1000 * std::sqrt(d2));
    }
    ss += pss;
    result.point_spread_mm[j] = 1000 * std::sqrt(pss / nv);
  }
  for (std::size_t i = 0; i < nv; ++i) {
    result.view_spread_mm.push_back(1000 * std::sqrt(view_ss[i] / n));
  }
  result.spread_rms_mm = 1000 * std::sqrt(ss / (n * nv));
  std::vector<Point2> ref;
  final_problem.Points(T, 0, ref);
  result.target_odom = ref[0];
  return out;
}

// Every view's RMS distance (mm) to the consensus of the `kept` views under a fit (the
// views not kept included, against the same consensus).
std::vector<double> ViewSpreads(const std::vector<RobotView>& views,
                                const std::vector<std::vector<int>>& syms, const Phase2Fit& fit,
                                const std::vector<int>& kept) {
  const std::size_t n = views[0].points_floor.size();
  const std::vector<RobotView> posed = ModelPoses(views, fit.correction, fit.scale);
  const Phase2Problem all{posed, syms};
  std::vector<std::vector<Point2>> pts(posed.size());
  for (std::size_t i = 0; i < posed.size(); ++i) all.Points(fit.result.T_base_floor, i, pts[i]);
  const auto& first = pts[kept[0]];
  auto matched = [&](std::size_t i) {
    double best = std::numeric_limits<double>::infinity();
    std::vector<Point2> m(n);
    for (const auto& sym : syms) {
      double d = 0;
      for (std::size_t j = 0; j < n; ++j) d += SquaredNorm(pts[i][sym[j]] - first[j]);
      if (d < best) {
        best = d;
        for (std::size_t j = 0; j < n; ++j) m[j] = pts[i][sym[j]];
      }
    }
    return m;
  };
  std::vector<Point2> mean(n);
  for (int i : kept) {
    const auto m = matched(i);
    for (std::size_t j = 0; j < n; ++j) mean[j] += m[j] / static_cast<double>(kept.size());
  }
  std::vector<double> out(posed.size(), 0.0);
  for (std::size_t i = 0; i < posed.size(); ++i) {
    const auto m = matched(i);
    double s2 = 0;
    for (std::size_t j = 0; j < n; ++j) s2 += SquaredNorm(m[j] - mean[j]);
    out[i] = 1000 * std::sqrt(s2 / n);
  }
  return out;
}

}  // namespace

Expected<Phase2Result> CalibrateRobot(const std::vector<RobotView>& views,
                                      const std::vector<std::vector<int>>& symmetries,
                                      const Phase2Options& options) {
  if (auto ok = Validate(options); !ok) return tl::unexpected(ok.error());
  if (views.size() < 2) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "phase 2 needs at least 2 views of the same target, got {}", views.size());
  }
  const std::size_t n = views[0].points_floor.size();
  if (n == 0) return MakeError(ErrorCode::kInvalidArgument, "view 0 has no target points");
  for (std::size_t i = 0; i < views.size(); ++i) {
    if (!IsFinite(views[i].T_odom_base)) {
      return MakeError(ErrorCode::kInvalidArgument, "view {}: odometry pose is not finite", i);
    }
    if (views[i].points_floor.size() != n) {
      return MakeError(ErrorCode::kInvalidArgument, "view {}: {} target points, view 0 has {}", i,
                       views[i].points_floor.size(), n);
    }
    for (const auto& p : views[i].points_floor) {
      if (!IsFinite(p)) {
        return MakeError(ErrorCode::kInvalidArgument, "view {}: a floor point is not finite", i);
      }
    }
  }
  std::vector<std::vector<int>> syms = symmetries;
  if (syms.empty()) {
    syms.emplace_back(n);
    for (std::size_t j = 0; j < n; ++j) syms[0][j] = static_cast<int>(j);
  }
  for (const auto& s : syms) FLOORNAV_CHECK(s.size() == n);

  // Rotation between views: without it (dx, dy) is invisible (it adds the same offset to every
  // view when the yaw never changes). Odometry's and the camera's must both show it.
  auto rotation_span_deg = [](const std::vector<RobotView>& vs) {
    double lo = 0, hi = 0;
    for (const auto& v : vs) {
      const double d = AngleDifference(v.T_odom_base.yaw_rad, vs[0].T_odom_base.yaw_rad);
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
    return RadToDeg(hi - lo);
  };
  auto check_span = [&](double span_deg) -> Expected<void> {
    if (span_deg < options.min_rotation_deg) {
      return MakeError(ErrorCode::kIllPosed,
                       "the views span only {:.1f} deg of robot rotation; alpha, dx and dy are "
                       "ill-posed below {:.1f} deg: turn the robot between views",
                       span_deg, options.min_rotation_deg);
    }
    return {};
  };
  const double span_deg = rotation_span_deg(views);
  if (auto ok = check_span(span_deg); !ok) return tl::unexpected(ok.error());

  std::vector<double> correction(views.size(), 0.0);
  if (options.heading != "odometry") {
    auto c = CameraHeadingCorrections(views, syms, options);
    if (!c) return tl::unexpected(c.error());
    correction = std::move(*c);
    const std::vector<double> zero(views.size(), 0.0);
    if (auto ok = check_span(rotation_span_deg(ModelPoses(views, correction, zero))); !ok) {
      return tl::unexpected(ok.error());
    }
  }

  // Robust refit: each kept view left out in turn (a polish from the current fit). When
  // leaving one out divides the others' spread by more than outlier_factor compared with
  // leaving out a typical view, and it lies more than outlier_min_mm from their consensus,
  // it is dropped.
  std::vector<int> kept(views.size());
  for (std::size_t i = 0; i < views.size(); ++i) kept[i] = static_cast<int>(i);
  std::vector<int> dropped;
  auto solved = SolvePhase2(views, syms, options, kept, correction);
  if (!solved) return tl::unexpected(solved.error());
  Phase2Fit fit = std::move(*solved);
  while (static_cast<int>(dropped.size()) < options.max_dropped_views && kept.size() > 4) {
    std::vector<double> rest(kept.size(), std::numeric_limits<double>::infinity());
    std::vector<double> away(kept.size(), 0.0);
    for (std::size_t k = 0; k < kept.size(); ++k) {
      std::vector<int> others = kept;
      others.erase(others.begin() + static_cast<std::ptrdiff_t>(k));
      auto without = SolvePhase2(views, syms, options, others, correction, fit.result.T_base_floor);
      if (!without) continue;
      rest[k] = without->result.spread_rms_mm;
      away[k] = ViewSpreads(views, syms, *without, others)[kept[k]];
    }
    std::vector<double> sorted = rest;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2];
    const std::size_t w =
        static_cast<std::size_t>(std::min_element(rest.begin(), rest.end()) - rest.begin());
    if (!(rest[w] * options.outlier_factor < median && away[w] > options.outlier_min_mm)) break;
    dropped.push_back(kept[w]);
    kept.erase(kept.begin() + static_cast<std::ptrdiff_t>(w));
    auto refit = SolvePhase2(views, syms, options, kept, correction);
    if (!refit) return tl::unexpected(refit.error());
    fit = std::move(*refit);
  }
  Phase2Result result = std::move(fit.result);
  result.view_spread_mm = ViewSpreads(views, syms, fit, kept);
  std::sort(dropped.begin(), dropped.end());
  result.dropped_views = dropped;
  result.rotation_span_deg = span_deg;
  for (double c : fit.correction) result.heading_correction_deg.push_back(RadToDeg(c));
  for (std::size_t i = 0; i < views.size(); ++i) {
    const double dist = i == 0 ? 0.0
                               : Distance(views[i - 1].T_odom_base.translation(),
                                          views[i].T_odom_base.translation());
    result.step_length_correction_mm.push_back(1000 * fit.scale[i] * dist);
  }
  if (result.spread_rms_mm > options.max_spread_mm) {
    const auto worst = std::max_element(result.view_spread_mm.begin(), result.view_spread_mm.end());
    return MakeError(ErrorCode::kIllPosed,
                     "the views disagree on where the target lies: point spread rms {:.1f} mm "
                     "(limit {:.1f} mm), worst view {} at {:.1f} mm; check that the target did not "
                     "move and retake the views with short turns in place and short straight moves",
                     result.spread_rms_mm, options.max_spread_mm,
                     worst - result.view_spread_mm.begin(), *worst);
  }
  return result;
}

}  // namespace floornav::camera
