#include "floornav/nav/scan_tracker.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "floornav/core/check.h"
#include "floornav/nav/internal/options_check.h"

namespace floornav::nav {

Expected<void> Validate(const TrackingOptions& o) {
  if (o.column_step < 1) return MakeError(ErrorCode::kConfig, "tracking.column_step must be >= 1");
  if (auto ok =
          detail::RequirePositive("tracking", {{o.max_point_range_m, "max_point_range_m"},
                                               {o.field_max_m, "field_max_m"},
                                               {o.point_sigma_m, "point_sigma_m"},
                                               {o.robust_scale_m, "robust_scale_m"},
                                               {o.inlier_m, "inlier_m"},
                                               {o.prior_xy_m, "prior_xy_m"},
                                               {o.prior_yaw_rad, "prior_yaw_rad"},
                                               {o.prior_yaw_measured_rad, "prior_yaw_measured_rad"},
                                               {o.max_step_m, "max_step_m"},
                                               {o.max_step_yaw_rad, "max_step_yaw_rad"},
                                               {o.large_agree_m, "large_agree_m"},
                                               {o.large_agree_yaw_rad, "large_agree_yaw_rad"}});
      !ok)
    return ok;
  if (o.min_points < 3 || o.min_inliers < 3)
    return MakeError(ErrorCode::kConfig, "tracking.min_points and min_inliers must be >= 3");
  if (!(o.min_inlier_fraction >= 0 && o.min_inlier_fraction <= 1))
    return MakeError(ErrorCode::kConfig, "tracking.min_inlier_fraction must lie in [0, 1]");
  if (!(o.max_turn_rate_radps >= 0) || !std::isfinite(o.max_turn_rate_radps))
    return MakeError(ErrorCode::kConfig, "tracking.max_turn_rate_radps must be >= 0");
  if (!(o.min_front_clearance_m >= 0) || !std::isfinite(o.min_front_clearance_m))
    return MakeError(ErrorCode::kConfig, "tracking.min_front_clearance_m must be >= 0");
  if (!(o.wide_search_scale >= 1) || !std::isfinite(o.wide_search_scale))
    return MakeError(ErrorCode::kConfig, "tracking.wide_search_scale must be >= 1");
  if (o.large_correction_frames < 0)
    return MakeError(ErrorCode::kConfig, "tracking.large_correction_frames must be >= 0");
  if (o.iterations < 1 || o.iterations > 100)
    return MakeError(ErrorCode::kConfig, "tracking.iterations must lie in [1, 100]");
  return {};
}

ScanTracker::ScanTracker(const camera::FloorCamera& camera, const TrackingOptions& options)
    : camera_(camera), options_(options), width_(camera.width_px), height_(camera.height_px) {
  FLOORNAV_CHECK_MSG(Validate(options).has_value(), "invalid TrackingOptions");
}

std::vector<Point2> ScanTracker::FootPoints(const cv::Mat& floor_mask,
                                            const mapping::FrameIntegrator& integrator) const {
  std::vector<Point2> points;
  if (floor_mask.empty() || floor_mask.type() != CV_8UC1 || floor_mask.cols != width_ ||
      floor_mask.rows != height_ || integrator.width_px() != width_ ||
      integrator.height_px() != height_)
    return points;
  const std::vector<int> feet = integrator.FindFeet(floor_mask);
  const double max_r2 = options_.max_point_range_m * options_.max_point_range_m;
  for (int u = options_.column_step / 2; u < width_; u += options_.column_step) {
    const int v = feet[static_cast<std::size_t>(u)];
    if (v < 0 || v >= height_) continue;  // no foot in range, or a blind column
    const auto p = camera::PixelToBase(camera_, {static_cast<double>(u), static_cast<double>(v)});
    if (!p || !IsFinite(*p) || SquaredNorm(*p) > max_r2) continue;
    points.push_back(*p);
  }
  return points;
}

namespace {

// The obstacle cells of the window with, for every cell, its nearest obstacle cell (distance
// transform with labels) and each obstacle cell's local line (PCA of its 5x5 neighbourhood).
struct NearestObstacle {
  cv::Mat occupied;  // CV_8U, 0 at obstacle cells (distanceTransform's convention)
  cv::Mat dist;      // CV_32F, cells
  cv::Mat labels;    // CV_32S
  std::vector<cv::Point> label_cell;
  struct Line {
    bool computed = false;
    bool is_line = false;
    Point2 normal;
  };
  mutable std::vector<Line> lines;

  void Build() {
    cv::distanceTransform(occupied, dist, labels, cv::DIST_L2, cv::DIST_MASK_5,
                          cv::DIST_LABEL_PIXEL);
    int max_label = 0;
    for (int y = 0; y < labels.rows; ++y) {
      const int* l = labels.ptr<int>(y);
      for (int x = 0; x < labels.cols; ++x) max_label = std::max(max_label, l[x]);
    }
    label_cell.assign(static_cast<std::size_t>(max_label) + 1, cv::Point(-1, -1));
    for (int y = 0; y < occupied.rows; ++y) {
      const std::uint8_t* o = occupied.ptr<std::uint8_t>(y);
      const int* l = labels.ptr<int>(y);
      for (int x = 0; x < occupied.cols; ++x)
        if (o[x] == 0) label_cell[static_cast<std::size_t>(l[x])] = {x, y};
    }
    lines.assign(label_cell.size(), Line{});
  }

  const Line& LineAt(int label) const {
    Line& line = lines[static_cast<std::size_t>(label)];
    if (line.computed) return line;
    line.computed = true;
    const cv::Point c = label_cell[static_cast<std::size_t>(label)];
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    int n = 0;
    for (int dy = -2; dy <= 2; ++dy) {
      const int y = c.y + dy;
      if (y < 0 || y >= occupied.rows) continue;
      const std::uint8_t* o = occupied.ptr<std::uint8_t>(y);
      for (int dx = -2; dx <= 2; ++dx) {
        const int x = c.x + dx;
        if (x < 0 || x >= occupied.cols || o[x] != 0) continue;
        sx += dx, sy += dy, sxx += dx * dx, syy += dy * dy, sxy += dx * dy;
        ++n;
      }
    }
    if (n < 3) return line;
    const double mx = sx / n, my = sy / n;
    const double cxx = sxx / n - mx * mx, cyy = syy / n - my * my, cxy = sxy / n - mx * my;
    // Eigenvalues of the 2x2 covariance.
    const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
    const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
    const double l_max = tr / 2 + disc, l_min = tr / 2 - disc;
    if (!(l_max > 0.5) || l_min > 0.15 * l_max) return line;  // a blob or a corner
    // The normal: the eigenvector of the smallest eigenvalue.
    Point2 nrm = std::abs(cxy) > 1e-12 ? Point2{cxy, l_min - cxx}
                                       : (cxx < cyy ? Point2{1, 0} : Point2{0, 1});
    const double len = Norm(nrm);
    if (!(len > 0)) return line;
    line.normal = (1.0 / len) * nrm;
    line.is_line = true;
    return line;
  }
};

// The map window a match may reach: the predicted points' bounds plus the search reach (the
// field, widened by `wide`, the largest step and the largest turn's sweep at max range).
mapping::CellBounds MatchWindow(const std::vector<Point2>& points_base, const Pose2& predicted,
                                const mapping::VoteGrid& map, const TrackingOptions& o,
                                double wide) {
  double lx = 1e18, ly = 1e18, hx = -1e18, hy = -1e18;
  for (Point2 pb : points_base) {
    const Point2 p = predicted * pb;
    lx = std::min(lx, p.x), ly = std::min(ly, p.y), hx = std::max(hx, p.x), hy = std::max(hy, p.y);
  }
  const double reach = wide * o.field_max_m + o.max_step_m +
                       o.max_step_yaw_rad * o.max_point_range_m + 2 * map.resolution_m();
  const mapping::CellIndex c0 = map.CellAt({lx - reach, ly - reach});
  const mapping::CellIndex c1 = map.CellAt({hx + reach, hy + reach});
  return mapping::CellBounds{c0.x, c0.y, c1.x + 1, c1.y + 1};
}

// The window's obstacle image (CV_8U, 0 at obstacle cells, 255 elsewhere) and how many obstacle
// cells it holds.
struct ObstacleImage {
  cv::Mat free_img;
  int obstacles = 0;
};

// Where the reference map knows a cell, it says whether the cell is an obstacle; the live map
// only fills in what the reference never saw. A live map built from a pose a little off (after a
// relocalization) would otherwise hold the pose where it is, and a person standing on the
// reference's floor is nothing to match. `reference` is used only at the map's resolution.
ObstacleImage WindowObstacles(const mapping::VoteGrid& map, const mapping::OccupancyGrid* reference,
                              const mapping::CellBounds& bounds) {
  const int w = bounds.width(), h = bounds.height();
  const std::vector<std::int8_t> votes = map.VotesIn(bounds);
  ObstacleImage image;
  image.free_img = cv::Mat(h, w, CV_8UC1, cv::Scalar(255));
  const int occ = map.options().occupied_threshold;
  std::optional<mapping::CellIndex> ref0;
  if (reference && reference->width() > 0 &&
      std::abs(reference->resolution_m() - map.resolution_m()) < 1e-9)
    ref0 = reference->geometry().CellAt(map.CellCenter({bounds.min_x, bounds.min_y}));
  for (int y = 0; y < h; ++y) {
    std::uint8_t* row = image.free_img.ptr<std::uint8_t>(y);
    const std::int8_t* vrow = votes.data() + static_cast<std::size_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      bool occupied = vrow[x] <= occ;
      if (ref0) {
        const mapping::CellIndex rc{ref0->x + x, ref0->y + y};
        const mapping::CellState r =
            reference->geometry().Contains(rc) ? reference->at(rc) : mapping::CellState::kUnknown;
        if (r != mapping::CellState::kUnknown) occupied = r == mapping::CellState::kOccupied;
      }
      if (occupied) {
        row[x] = 0;
        ++image.obstacles;
      }
    }
  }
  return image;
}

// The likelihood field of one match: the window's nearest obstacles, placed in the map.
class MatchField {
 public:
  MatchField(const ObstacleImage& image, const mapping::VoteGrid& map,
             const mapping::CellBounds& bounds)
      : w_(bounds.width()),
        h_(bounds.height()),
        res_(map.resolution_m()),
        inv_res_(1.0 / res_),
        cc_(map.CellCenter({bounds.min_x, bounds.min_y})) {
    near_.occupied = image.free_img;
    near_.Build();
  }

  // One residual (point to the local line) or two (point to the cell, at corners and blobs)
  // per point of `points_base` at `pose` (x, y, yaw) against its nearest obstacle cell within
  // field_max_m; calls point_done() before each point and f(residual, jacobian) per residual.
  template <class F, class D>
  void ForEachResidual(const std::vector<Point2>& points_base, const Eigen::Vector3d& pose,
                       double field_max_m, F&& f, D&& point_done) const {
    const double c = std::cos(pose[2]), s = std::sin(pose[2]);
    for (Point2 pb : points_base) {
      point_done();
      const Point2 p{pose[0] + c * pb.x - s * pb.y, pose[1] + s * pb.x + c * pb.y};
      const int ix = static_cast<int>(std::lround((p.x - cc_.x) * inv_res_));
      const int iy = static_cast<int>(std::lround((p.y - cc_.y) * inv_res_));
      if (ix < 0 || iy < 0 || ix >= w_ || iy >= h_) continue;
      if (near_.dist.at<float>(iy, ix) * res_ > field_max_m) continue;
      const int label = near_.labels.at<int>(iy, ix);
      const cv::Point qc = near_.label_cell[static_cast<std::size_t>(label)];
      if (qc.x < 0) continue;
      const Point2 q{cc_.x + qc.x * res_, cc_.y + qc.y * res_};
      const Point2 dp_dyaw{-s * pb.x - c * pb.y, c * pb.x - s * pb.y};
      const auto& line = near_.LineAt(label);
      if (line.is_line) {
        const Point2 n = line.normal;
        f(Dot(n, p - q), Eigen::Vector3d(n.x, n.y, Dot(n, dp_dyaw)));
      } else {
        f(p.x - q.x, Eigen::Vector3d(1.0, 0.0, dp_dyaw.x));
        f(p.y - q.y, Eigen::Vector3d(0.0, 1.0, dp_dyaw.y));
      }
    }
  }

 private:
  int w_ = 0;
  int h_ = 0;
  double res_ = 0.0;
  double inv_res_ = 0.0;
  Point2 cc_;  // the centre of the window's first cell
  NearestObstacle near_;
};

// Gauss-Newton from `x` with a prior centred on `centre` (standard deviations prior_xy_m and
// `prior_yaw`), Cauchy weights; the field, the robust scale and the prior's standard
// deviations all multiplied by `scale`.
Eigen::Vector3d SolvePose(const MatchField& field, const std::vector<Point2>& points_base,
                          const TrackingOptions& o, double prior_yaw, Eigen::Vector3d x,
                          const Eigen::Vector3d& centre, double scale) {
  const double point_info = 1.0 / (o.point_sigma_m * o.point_sigma_m);
  const double pxy = scale * o.prior_xy_m, pyaw = scale * prior_yaw;
  const Eigen::Vector3d prior(1.0 / (pxy * pxy), 1.0 / (pxy * pxy), 1.0 / (pyaw * pyaw));
  const double robust = scale * o.robust_scale_m;
  const double inv_c2 = 1.0 / (robust * robust);
  for (int it = 0; it < o.iterations; ++it) {
    Eigen::Matrix3d H = prior.asDiagonal();
    Eigen::Vector3d g = prior.cwiseProduct(x - centre);
    field.ForEachResidual(
        points_base, x, scale * o.field_max_m,
        [&](double r, const Eigen::Vector3d& J) {
          const double wgt = point_info / (1.0 + r * r * inv_c2);
          H.noalias() += wgt * J * J.transpose();
          g.noalias() += wgt * r * J;
        },
        [] {});
    const Eigen::Vector3d step = H.ldlt().solve(-g);
    if (!step.allFinite()) break;
    x += step;
    if (step.head<2>().norm() < 1e-4 && std::abs(step[2]) < 1e-4) break;
  }
  return x;
}

struct MatchFit {
  int inliers = 0;
  double rms_m = 0.0;  // the inliers' residual
};

// Inliers are points (a corner point's two residuals must both be within inlier_m), so the
// inlier fraction says how much of the frame the map explains.
MatchFit EvaluatePose(const MatchField& field, const std::vector<Point2>& points_base,
                      const TrackingOptions& o, const Eigen::Vector3d& x) {
  double sum2 = 0.0;
  int inliers = 0;
  int state = 0;  // the current point: 0 none yet, 1 all residuals in, 2 one out
  double point_sum2 = 0.0;
  auto close_point = [&] {
    if (state == 1) {
      ++inliers;
      sum2 += point_sum2;
    }
    state = 0;
    point_sum2 = 0.0;
  };
  field.ForEachResidual(
      points_base, x, o.field_max_m,
      [&](double r, const Eigen::Vector3d&) {
        if (std::abs(r) < o.inlier_m) {
          point_sum2 += r * r;
          if (state == 0) state = 1;
        } else {
          state = 2;
        }
      },
      close_point);
  close_point();
  return {inliers, inliers > 0 ? std::sqrt(sum2 / inliers) : 0.0};
}

}  // namespace

bool ScanTracker::Enough(int inliers, int points) const {
  return inliers >= options_.min_inliers && inliers >= options_.min_inlier_fraction * points;
}

TrackResult ScanTracker::Match(const std::vector<Point2>& points_base, const Pose2& predicted,
                               const mapping::VoteGrid& map,
                               const mapping::OccupancyGrid* reference, bool motion_measured,
                               bool wide_search) const {
  const TrackingOptions& o = options_;
  TrackResult result;
  result.T_map_base = predicted;
  result.proposed = predicted;
  result.points = static_cast<int>(points_base.size());
  if (result.points < o.min_points || !IsFinite(predicted)) {
    result.reason = "too few foot points";
    return result;
  }
  const double wide = wide_search ? o.wide_search_scale : 1.0;  // Validate: >= 1
  const mapping::CellBounds bounds = MatchWindow(points_base, predicted, map, o, wide);
  const int w = bounds.width(), h = bounds.height();
  if (w <= 2 || h <= 2 || static_cast<long>(w) * h > 4'000'000) {
    result.reason = "bad window";
    return result;
  }
  const ObstacleImage obstacles = WindowObstacles(map, reference, bounds);
  if (obstacles.obstacles < o.min_inliers / 2) {
    result.reason = "no map obstacles near";
    return result;
  }
  const MatchField field(obstacles, map, bounds);
  const double prior_yaw = motion_measured ? o.prior_yaw_measured_rad : o.prior_yaw_rad;
  const Eigen::Vector3d x_pred(predicted.x, predicted.y, predicted.yaw_rad);
  Eigen::Vector3d x = SolvePose(field, points_base, o, prior_yaw, x_pred, x_pred, 1.0);
  MatchFit fit = EvaluatePose(field, points_base, o, x);
  if (!Enough(fit.inliers, result.points) && wide > 1.0) {
    // Too far off for the field: search wide (field, robust scale and prior all wider), then
    // refine at the normal scale about the wide result. Kept only if the map then explains
    // enough of the frame.
    const Eigen::Vector3d x_wide =
        SolvePose(field, points_base, o, prior_yaw, x_pred, x_pred, wide);
    const Eigen::Vector3d x_refined =
        SolvePose(field, points_base, o, prior_yaw, x_wide, x_wide, 1.0);
    const MatchFit wide_fit = EvaluatePose(field, points_base, o, x_refined);
    if (Enough(wide_fit.inliers, result.points)) {
      x = x_refined;
      fit = wide_fit;
    }
  }
  Judge(Pose2{x[0], x[1], NormalizeAngle(x[2])}, fit.inliers, fit.rms_m, predicted, result);
  return result;
}

void ScanTracker::Judge(const Pose2& corrected, int inliers, double rms_m, const Pose2& predicted,
                        TrackResult& result) const {
  const TrackingOptions& o = options_;
  result.proposed = corrected;
  result.correction_m = Distance(corrected.translation(), predicted.translation());
  result.correction_yaw_rad = AngleDifference(corrected.yaw_rad, predicted.yaw_rad);
  result.inliers = inliers;
  result.rms_m = rms_m;
  if (!IsFinite(corrected)) {
    result.reason = "diverged";
  } else if (!Enough(result.inliers, result.points)) {
    result.reason = "too few inliers";
  } else if (result.correction_m > o.max_step_m ||
             std::abs(result.correction_yaw_rad) > o.max_step_yaw_rad) {
    result.reason = kCorrectionTooLarge;
  } else {
    result.accepted = true;
    result.T_map_base = corrected;
  }
}

}  // namespace floornav::nav
