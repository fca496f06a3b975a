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

using internal::FitRigid;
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

}  // namespace floornav::camera
