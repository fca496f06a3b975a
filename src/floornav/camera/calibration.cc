#include "floornav/camera/calibration.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "floornav/camera/internal/least_squares.h"
#include "floornav/core/check.h"

namespace floornav::camera {

Expected<void> Validate(const Phase1Options& o) {
  if (o.method != "lengths" && o.method != "reprojection") {
    return MakeError(ErrorCode::kConfig, "method must be 'lengths' or 'reprojection', got '{}'",
                     o.method);
  }
  if (o.max_iterations < 1 || o.max_iterations > 10000) {
    return MakeError(ErrorCode::kConfig, "max_iterations must be in [1, 10000], got {}",
                     o.max_iterations);
  }
  return {};
}

Expected<void> Validate(const Phase2Options& o) {
  if (!(o.max_offset_m > 0 && o.max_offset_m < 100)) {
    return MakeError(ErrorCode::kConfig, "max_offset_m must be in (0, 100), got {}",
                     o.max_offset_m);
  }
  if (o.cells_per_axis < 4 || o.cells_per_axis > 64) {
    return MakeError(ErrorCode::kConfig, "cells_per_axis must be in [4, 64], got {}",
                     o.cells_per_axis);
  }
  if (o.search_levels < 1 || o.search_levels > 40) {
    return MakeError(ErrorCode::kConfig, "search_levels must be in [1, 40], got {}",
                     o.search_levels);
  }
  if (o.search_branches < 1 || o.search_branches > 100) {
    return MakeError(ErrorCode::kConfig, "search_branches must be in [1, 100], got {}",
                     o.search_branches);
  }
  if (o.heading != "camera" && o.heading != "odometry") {
    return MakeError(ErrorCode::kConfig, "heading must be 'camera' or 'odometry', got '{}'",
                     o.heading);
  }
  if (!(o.odometry_distance_sigma_m_per_sqrt_m >= 0) || !(o.point_sigma_mm > 0)) {
    return MakeError(ErrorCode::kConfig,
                     "need odometry_distance_sigma_m_per_sqrt_m >= 0 and point_sigma_mm > 0");
  }
  if (!(o.max_heading_disagreement_deg > 0 && o.max_heading_disagreement_deg <= 45)) {
    return MakeError(ErrorCode::kConfig, "max_heading_disagreement_deg must be in (0, 45], got {}",
                     o.max_heading_disagreement_deg);
  }
  if (!(o.outlier_factor > 1) || !(o.outlier_min_mm >= 0) || o.max_dropped_views < 0) {
    return MakeError(ErrorCode::kConfig,
                     "need outlier_factor > 1, outlier_min_mm >= 0, max_dropped_views >= 0");
  }
  if (!(o.max_spread_mm > 0)) {
    return MakeError(ErrorCode::kConfig, "max_spread_mm must be > 0, got {}", o.max_spread_mm);
  }
  if (!(o.min_rotation_deg >= 0 && o.min_rotation_deg < 180)) {
    return MakeError(ErrorCode::kConfig, "min_rotation_deg must be in [0, 180), got {}",
                     o.min_rotation_deg);
  }
  return {};
}

namespace {

using internal::LevenbergMarquardt;
using internal::LmOptions;

Point2 ApplyH(const Eigen::Matrix3d& H, Point2 p) {
  const Eigen::Vector3d q = H * Eigen::Vector3d(p.x, p.y, 1);
  return {q.x() / q.z(), q.y() / q.z()};
}

// Similarity normalisation (Hartley): centroid to the origin, mean distance sqrt(2).
Eigen::Matrix3d NormalisingTransform(const std::vector<Point2>& pts) {
  Point2 c;
  for (const auto& p : pts) c += p;
  c = c / static_cast<double>(pts.size());
  double d = 0;
  for (const auto& p : pts) d += Distance(p, c);
  d /= static_cast<double>(pts.size());
  const double s = d > 1e-12 ? std::sqrt(2.0) / d : 1.0;
  Eigen::Matrix3d N;
  N << s, 0, -s * c.x, 0, s, -s * c.y, 0, 0, 1;
  return N;
}

// Least-squares rigid transform (rotation + translation, no reflection) with R*a + t ~ b.
Pose2 FitRigid(const std::vector<Point2>& a, const std::vector<Point2>& b) {
  Point2 ca, cb;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ca += a[i];
    cb += b[i];
  }
  ca = ca / static_cast<double>(a.size());
  cb = cb / static_cast<double>(b.size());
  double sc = 0, sd = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Point2 pa = a[i] - ca, pb = b[i] - cb;
    sd += Dot(pa, pb);
    sc += Cross(pa, pb);
  }
  const double yaw = std::atan2(sc, sd);
  const Pose2 R{0, 0, yaw};
  const Point2 t = cb - R * ca;
  return {t.x, t.y, yaw};
}

Eigen::Matrix3d PoseMatrix(const Pose2& p) {
  const double c = std::cos(p.yaw_rad), s = std::sin(p.yaw_rad);
  Eigen::Matrix3d T;
  T << c, -s, p.x, s, c, p.y, 0, 0, 1;
  return T;
}

Expected<void> CheckViewGeometry(const TargetDescription& target, const std::vector<Point2>& pts,
                                 std::size_t view) {
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!IsFinite(pts[i])) {
      return MakeError(ErrorCode::kInvalidArgument, "view {}: point {} is not finite", view, i);
    }
  }
  for (std::size_t i = 0; i < pts.size(); ++i) {
    for (std::size_t j = i + 1; j < pts.size(); ++j) {
      if (Distance(pts[i], pts[j]) < 0.5) {
        return MakeError(ErrorCode::kIllPosed,
                         "view {}: points {} and {} coincide at ({:.1f}, {:.1f}) px", view, i, j,
                         pts[i].x, pts[i].y);
      }
    }
  }
  if (target.kind == TargetDescription::Kind::kSquare) {
    for (int i = 0; i < 4; ++i) {
      const Point2 a = pts[i], b = pts[(i + 1) % 4], c = pts[(i + 2) % 4];
      const double scale = std::max({SquaredNorm(b - a), SquaredNorm(c - b), SquaredNorm(c - a)});
      if (std::abs(Cross(b - a, c - a)) < 0.02 * scale) {
        return MakeError(ErrorCode::kIllPosed, "view {}: vertices {}, {} and {} are collinear",
                         view, i, (i + 1) % 4, (i + 2) % 4);
      }
    }
  } else {
    // Any board: its points must span two dimensions.
    Point2 c;
    for (const auto& p : pts) c += p / static_cast<double>(pts.size());
    double sxx = 0, sxy = 0, syy = 0;
    for (const auto& p : pts) {
      sxx += (p.x - c.x) * (p.x - c.x);
      sxy += (p.x - c.x) * (p.y - c.y);
      syy += (p.y - c.y) * (p.y - c.y);
    }
    const double tr = sxx + syy, det = sxx * syy - sxy * sxy;
    if (!(det > 1e-6 * tr * tr)) {
      return MakeError(ErrorCode::kIllPosed, "view {}: the board's points are collinear", view);
    }
  }
  return {};
}

}  // namespace

Expected<Eigen::Matrix3d> FitHomographyDlt(const std::vector<Point2>& model,
                                           const std::vector<Point2>& pixels) {
  if (model.size() < 4 || model.size() != pixels.size()) {
    return MakeError(ErrorCode::kIllPosed, "a homography needs 4 or more point pairs, got {}",
                     std::min(model.size(), pixels.size()));
  }
  const Eigen::Matrix3d Nm = NormalisingTransform(model);
  const Eigen::Matrix3d Np = NormalisingTransform(pixels);
  const int n = static_cast<int>(model.size());
  Eigen::MatrixXd A(2 * n, 9);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d m = Nm * Eigen::Vector3d(model[i].x, model[i].y, 1);
    const Eigen::Vector3d p = Np * Eigen::Vector3d(pixels[i].x, pixels[i].y, 1);
    const double x = m.x(), y = m.y(), u = p.x(), v = p.y();
    A.row(2 * i) << -x, -y, -1, 0, 0, 0, u * x, u * y, u;
    A.row(2 * i + 1) << 0, 0, 0, -x, -y, -1, v * x, v * y, v;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd h = svd.matrixV().col(8);
  const Eigen::VectorXd sv = svd.singularValues();
  // A unique solution needs the null space to be one-dimensional.
  if (sv.size() >= 8 && !(sv(7) > 1e-9 * sv(0))) {
    return MakeError(ErrorCode::kIllPosed, "degenerate point configuration (collinear points?)");
  }
  Eigen::Matrix3d Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  Eigen::Matrix3d H = Np.inverse() * Hn * Nm;
  if (!H.allFinite() || !(std::abs(H.determinant()) > 1e-14 * std::pow(H.norm(), 3))) {
    return MakeError(ErrorCode::kIllPosed, "degenerate homography (collinear points?)");
  }
  H /= H.norm();
  return H;
}

double ReprojectionRmsPx(const Eigen::Matrix3d& H, const std::vector<Point2>& model,
                         const std::vector<Point2>& pixels) {
  double ss = 0;
  for (std::size_t i = 0; i < model.size(); ++i) {
    ss += SquaredNorm(ApplyH(H, model[i]) - pixels[i]);
  }
  return model.empty() ? 0.0 : std::sqrt(ss / model.size());
}

Expected<Phase1Result> CalibrateFloor(const TargetDescription& target,
                                      const std::vector<std::vector<Point2>>& views_px,
                                      const Phase1Options& options) {
  if (auto ok = Validate(target); !ok) return tl::unexpected(ok.error());
  if (auto ok = Validate(options); !ok) return tl::unexpected(ok.error());
  if (views_px.empty()) return MakeError(ErrorCode::kInvalidArgument, "no views given");
  const std::vector<Point2> model = ModelPoints(target);
  const auto segments = KnownSegments(target);
  std::vector<Point2> all;
  for (std::size_t k = 0; k < views_px.size(); ++k) {
    if (views_px[k].size() != model.size()) {
      return MakeError(ErrorCode::kInvalidArgument, "view {}: expected {} points, got {}", k,
                       model.size(), views_px[k].size());
    }
    if (auto ok = CheckViewGeometry(target, views_px[k], k); !ok) return tl::unexpected(ok.error());
    all.insert(all.end(), views_px[k].begin(), views_px[k].end());
  }
  // DLT on the first view: the model frame of view 0 is F.
  auto dlt = FitHomographyDlt(model, views_px[0]);
  if (!dlt) return tl::unexpected(Annotate(dlt.error(), "view 0"));
  Phase1Result result;
  result.dlt_reprojection_rms_px = ReprojectionRmsPx(*dlt, model, views_px[0]);

  // Normalised parametrisation: G~ = Nf * G * Np^-1 with G = H^-1, G~(2,2) = 1.
  const double unit = target.side_m;
  const Eigen::Matrix3d Np = NormalisingTransform(all);
  const Eigen::Matrix3d Np_inv = Np.inverse();
  Eigen::Matrix3d Nf = Eigen::Matrix3d::Identity();
  Nf(0, 0) = Nf(1, 1) = 1.0 / unit;
  const Eigen::Matrix3d Nf_inv = Nf.inverse();
  Eigen::Matrix3d Gn = Nf * dlt->inverse() * Np_inv;
  if (!(std::abs(Gn(2, 2)) > 1e-9 * Gn.norm())) {
    return MakeError(ErrorCode::kIllPosed, "the target's centroid lies on the horizon");
  }
  Gn /= Gn(2, 2);
  auto to_params = [](const Eigen::Matrix3d& G) {
    Eigen::VectorXd x(8);
    for (int i = 0; i < 8; ++i) x[i] = G(i / 3, i % 3);
    return x;
  };
  auto from_params = [](const Eigen::VectorXd& x) {
    Eigen::Matrix3d G;
    for (int i = 0; i < 8; ++i) G(i / 3, i % 3) = x[i];
    G(2, 2) = 1;
    return G;
  };
  // Normalised pixels per view.
  std::vector<std::vector<Eigen::Vector3d>> pn(views_px.size());
  for (std::size_t k = 0; k < views_px.size(); ++k) {
    for (const auto& p : views_px[k]) pn[k].push_back(Np * Eigen::Vector3d(p.x, p.y, 1));
  }
  constexpr double kBehind = 1e3;  // residual for a point mapped behind the camera
  auto length_residuals = [&](const Eigen::VectorXd& x) {
    const Eigen::Matrix3d G = from_params(x);
    Eigen::VectorXd r(static_cast<int>(views_px.size() * segments.size()));
    int i = 0;
    for (std::size_t k = 0; k < views_px.size(); ++k) {
      std::vector<Point2> f(pn[k].size());
      bool ok = true;
      for (std::size_t j = 0; j < pn[k].size(); ++j) {
        const Eigen::Vector3d q = G * pn[k][j];
        if (!(q.z() > 1e-9)) ok = false;
        f[j] = {q.x() / q.z(), q.y() / q.z()};
      }
      for (const auto& [a, b] : segments) {
        const double true_len = Distance(model[a], model[b]) / unit;
        r[i++] = ok ? Distance(f[a], f[b]) - true_len : kBehind;
      }
    }
    return r;
  };
  LmOptions lm;
  lm.max_iterations = options.max_iterations;
  auto fit = LevenbergMarquardt(length_residuals, to_params(Gn), lm);
  result.iterations = fit.iterations;
  Eigen::Matrix3d G = Nf_inv * from_params(fit.x) * Np;
  if (!G.allFinite()) return MakeError(ErrorCode::kNotConverged, "phase 1 fit diverged");

  // Gauge: lengths leave the floor frame free; put view 0's target back on the model.
  auto floor_points = [&](const Eigen::Matrix3d& Gm, std::size_t k) {
    std::vector<Point2> f;
    for (const auto& p : views_px[k]) f.push_back(ApplyH(Gm, p));
    return f;
  };
  {
    const Pose2 T_floor_model = FitRigid(model, floor_points(G, 0));
    G = PoseMatrix(Inverse(T_floor_model)) * G;
  }
  std::vector<Pose2> poses;
  for (std::size_t k = 0; k < views_px.size(); ++k) {
    poses.push_back(k == 0 ? Pose2{} : FitRigid(model, floor_points(G, k)));
  }

  if (options.method == "reprojection") {
    // Bundle polish: G~ plus one target pose per view after the first (in target units).
    const int nv = static_cast<int>(views_px.size());
    Eigen::Matrix3d G0n = Nf * G * Np_inv;
    G0n /= G0n(2, 2);
    Eigen::VectorXd x(8 + 3 * (nv - 1));
    x.head(8) = to_params(G0n);
    for (int k = 1; k < nv; ++k) {
      x[8 + 3 * (k - 1)] = poses[k].x / unit;
      x[8 + 3 * (k - 1) + 1] = poses[k].y / unit;
      x[8 + 3 * (k - 1) + 2] = poses[k].yaw_rad;
    }
    std::vector<Point2> model_n;
    for (const auto& m : model) model_n.push_back(m / unit);
    const std::size_t np = model.size();
    auto reprojection_residuals = [&](const Eigen::VectorXd& p) {
      const Eigen::Matrix3d Hn = from_params(p.head(8)).inverse();
      Eigen::VectorXd r(static_cast<int>(2 * np * nv));
      int i = 0;
      for (int k = 0; k < nv; ++k) {
        const Pose2 pose =
            k == 0 ? Pose2{}
                   : Pose2{p[8 + 3 * (k - 1)], p[8 + 3 * (k - 1) + 1], p[8 + 3 * (k - 1) + 2]};
        for (std::size_t j = 0; j < np; ++j) {
          const Point2 f = pose * model_n[j];
          const Eigen::Vector3d q = Hn * Eigen::Vector3d(f.x, f.y, 1);
          if (!(std::abs(q.z()) > 1e-12)) {
            r[i++] = kBehind;
            r[i++] = kBehind;
            continue;
          }
          r[i++] = q.x() / q.z() - pn[k][j].x();
          r[i++] = q.y() / q.z() - pn[k][j].y();
        }
      }
      return r;
    };
    auto polish = LevenbergMarquardt(reprojection_residuals, x, lm);
    result.iterations += polish.iterations;
    const Eigen::Matrix3d Gp = Nf_inv * from_params(polish.x.head(8)) * Np;
    if (Gp.allFinite() && polish.final_cost <= polish.initial_cost) {
      G = Gp;
      for (int k = 1; k < nv; ++k) {
        poses[k] = {polish.x[8 + 3 * (k - 1)] * unit, polish.x[8 + 3 * (k - 1) + 1] * unit,
                    polish.x[8 + 3 * (k - 1) + 2]};
      }
    }
  }

  Eigen::Matrix3d H = G.inverse();
  if (!H.allFinite() || !(std::abs(G.determinant()) > 1e-14 * std::pow(G.norm(), 3))) {
    return MakeError(ErrorCode::kIllPosed, "phase 1 produced a singular homography");
  }
  H /= H.norm();
  // Sign convention: floor points in front of the camera have w > 0.
  if ((H * Eigen::Vector3d(model[0].x, model[0].y, 1)).z() < 0) H = -H;
  result.H_image_floor = H;
  G = H.inverse();

  // Residuals a user can trust: segment lengths (mm) and vertex reprojection (px).
  double ss = 0;
  for (std::size_t k = 0; k < views_px.size(); ++k) {
    const auto f = floor_points(G, k);
    for (const auto& [a, b] : segments) {
      const double true_m = Distance(model[a], model[b]);
      const double e = (Distance(f[a], f[b]) - true_m) * 1000.0;
      result.segments.push_back({static_cast<int>(k), a, b, true_m, e});
      ss += e * e;
      result.segment_max_mm = std::max(result.segment_max_mm, std::abs(e));
    }
  }
  result.segment_rms_mm = std::sqrt(ss / result.segments.size());
  double rss = 0;
  std::size_t rn = 0;
  for (std::size_t k = 0; k < views_px.size(); ++k) {
    if (options.method == "lengths" && k > 0) poses[k] = FitRigid(model, floor_points(G, k));
    double vss = 0;
    for (std::size_t j = 0; j < model.size(); ++j) {
      const double e = Distance(ApplyH(H, poses[k] * model[j]), views_px[k][j]);
      vss += e * e;
      result.reprojection_max_px = std::max(result.reprojection_max_px, e);
    }
    rss += vss;
    rn += model.size();
    result.view_reprojection_rms_px.push_back(std::sqrt(vss / model.size()));
  }
  result.reprojection_rms_px = std::sqrt(rss / rn);
  result.T_floor_target = poses;
  if (!std::isfinite(result.segment_rms_mm) || !std::isfinite(result.reprojection_rms_px)) {
    return MakeError(ErrorCode::kNotConverged, "phase 1 residuals are not finite");
  }
  return result;
}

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
