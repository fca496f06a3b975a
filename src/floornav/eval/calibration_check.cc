#include "floornav/eval/calibration_check.h"

#include <algorithm>
#include <cmath>

namespace floornav::eval {

namespace {

std::vector<Point2> SquareCornersWorld(const sim::FloorSquare& sq) {
  std::vector<Point2> out;
  const double h = 0.5 * sq.side_m;
  for (const Point2 c : {Point2{-h, -h}, Point2{h, -h}, Point2{h, h}, Point2{-h, h}}) {
    out.push_back(sq.pose * c);
  }
  return out;
}

}  // namespace

TruthCheck CheckAgainstTruth(const camera::FloorCamera& fitted, const camera::FloorCamera& truth,
                             const Pose2& true_pose0, const sim::FloorSquare& square,
                             const std::vector<Point2>& detected0) {
  TruthCheck t;
  std::vector<double> errors;
  for (double x = 0.0; x <= 3.0; x += 0.05) {
    for (double y = -2.0; y <= 2.0; y += 0.05) {
      const auto px = camera::BaseToPixel(truth, {x, y});
      if (!px || px->x < 0 || px->y < 0 || px->x > truth.width_px - 1 ||
          px->y > truth.height_px - 1)
        continue;
      const auto b = camera::PixelToBase(fitted, *px);
      errors.push_back(b ? Distance(*b, {x, y}) : 1e9);
    }
  }
  if (!errors.empty()) {
    std::sort(errors.begin(), errors.end());
    t.median_error_m = errors[errors.size() / 2];
    t.max_error_m = errors.back();
    t.points = static_cast<int>(errors.size());
  }
  // The true F: the square's corner the detector called 0 in the first view, x along 0 -> 1.
  const auto corners = SquareCornersWorld(square);
  std::vector<Point2> base;
  for (const auto& c : corners) base.push_back(Inverse(true_pose0) * c);
  auto nearest = [&](Point2 px) {
    int best = 0;
    double best_d = 1e18;
    for (int j = 0; j < 4; ++j) {
      const auto p = camera::BaseToPixel(truth, base[j]);
      const double d = p ? Distance(*p, px) : 1e18;
      if (d < best_d) {
        best_d = d;
        best = j;
      }
    }
    return best;
  };
  const int i0 = nearest(detected0[0]), i1 = nearest(detected0[1]);
  t.true_T_base_floor = {base[i0].x, base[i0].y,
                         std::atan2(base[i1].y - base[i0].y, base[i1].x - base[i0].x)};
  t.alpha_error_deg =
      RadToDeg(AngleDifference(fitted.T_base_floor.yaw_rad, t.true_T_base_floor.yaw_rad));
  t.dx_error_mm = 1000 * (fitted.T_base_floor.x - t.true_T_base_floor.x);
  t.dy_error_mm = 1000 * (fitted.T_base_floor.y - t.true_T_base_floor.y);
  return t;
}

}  // namespace floornav::eval
