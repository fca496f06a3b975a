#include "floornav/camera/internal/least_squares.h"

#include <Eigen/Cholesky>
#include <cmath>

namespace floornav::camera::internal {

Eigen::MatrixXd NumericJacobian(const ResidualFunction& f, const Eigen::VectorXd& x, double step) {
  Eigen::VectorXd xp = x;
  Eigen::MatrixXd J;
  for (int j = 0; j < x.size(); ++j) {
    const double h = step * std::max(1.0, std::abs(x[j]));
    xp[j] = x[j] + h;
    const Eigen::VectorXd fp = f(xp);
    xp[j] = x[j] - h;
    const Eigen::VectorXd fm = f(xp);
    xp[j] = x[j];
    if (j == 0) J.resize(fp.size(), x.size());
    J.col(j) = (fp - fm) / (2 * h);
  }
  return J;
}

LmResult LevenbergMarquardt(const ResidualFunction& f, Eigen::VectorXd x0,
                            const LmOptions& options) {
  LmResult result;
  result.x = std::move(x0);
  Eigen::VectorXd r = f(result.x);
  double cost = r.squaredNorm();
  result.initial_cost = cost;
  double lambda = 1e-3;
  for (int it = 0; it < options.max_iterations; ++it) {
    result.iterations = it + 1;
    const Eigen::MatrixXd J = NumericJacobian(f, result.x, options.step);
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    const Eigen::VectorXd diag =
        JtJ.diagonal().cwiseMax(1e-12 * std::max(1.0, JtJ.diagonal().maxCoeff()));
    bool improved = false;
    double new_cost = cost;
    for (int tries = 0; tries < 12; ++tries) {
      Eigen::MatrixXd A = JtJ;
      A.diagonal() += lambda * diag;
      const Eigen::VectorXd delta = A.ldlt().solve(-g);
      if (!delta.allFinite()) {
        lambda *= 10;
        continue;
      }
      const Eigen::VectorXd x_new = result.x + delta;
      const Eigen::VectorXd r_new = f(x_new);
      new_cost = r_new.allFinite() ? r_new.squaredNorm() : INFINITY;
      if (new_cost < cost) {
        result.x = x_new;
        r = r_new;
        lambda = std::max(lambda / 10, 1e-12);
        improved = true;
        break;
      }
      lambda *= 10;
    }
    if (!improved) {
      result.converged = true;  // no descent direction left: a (local) minimum
      break;
    }
    const double gain = cost - new_cost;
    cost = new_cost;
    if (gain <= options.relative_tolerance * std::max(cost, 1e-300) || cost < 1e-28) {
      result.converged = true;
      break;
    }
  }
  result.final_cost = cost;
  result.jacobian = NumericJacobian(f, result.x, options.step);
  return result;
}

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

}  // namespace floornav::camera::internal
