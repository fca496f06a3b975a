// A small dense Levenberg-Marquardt solver with numerical (central difference) Jacobians, for
// the calibration fits (a few dozen parameters at most). Private to the camera module.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "floornav/core/geometry.h"

namespace floornav::camera::internal {

using ResidualFunction = std::function<Eigen::VectorXd(const Eigen::VectorXd& x)>;

struct LmOptions {
  int max_iterations = 100;
  double relative_tolerance = 1e-12;  // stop when the cost improves less than this (relative)
  double step = 1e-6;                 // finite-difference step (parameters are normalised)
};

struct LmResult {
  Eigen::VectorXd x;
  double initial_cost = 0;  // sum of squared residuals
  double final_cost = 0;
  int iterations = 0;
  bool converged = false;
  Eigen::MatrixXd jacobian;  // at the solution
};

Eigen::MatrixXd NumericJacobian(const ResidualFunction& f, const Eigen::VectorXd& x, double step);
LmResult LevenbergMarquardt(const ResidualFunction& f, Eigen::VectorXd x0,
                            const LmOptions& options = {});

// Least-squares rigid transform (rotation + translation, no reflection) with R*a + t ~ b.
Pose2 FitRigid(const std::vector<Point2>& a, const std::vector<Point2>& b);

}  // namespace floornav::camera::internal
