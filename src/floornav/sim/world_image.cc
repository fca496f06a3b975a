#include "floornav/sim/world_image.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "floornav/sim/internal/scene.h"
#include "floornav/sim/renderer.h"

namespace floornav::sim {

cv::Mat DrawWorld(const World& world_in, const WorldImageOptions& options) {
  World world = world_in;
  FillDefaultBounds(world);
  const double s = options.pixels_per_m;
  const Point2 lo = world.bounds_min, hi = world.bounds_max;
  const int W = std::max(1, static_cast<int>(std::ceil((hi.x - lo.x) * s)));
  const int H = std::max(1, static_cast<int>(std::ceil((hi.y - lo.y) * s)));
  auto px = [&](Point2 p) {
    return cv::Point(static_cast<int>(std::lround((p.x - lo.x) * s)),
                     static_cast<int>(std::lround((hi.y - p.y) * s)));
  };
  auto poly = [&](const std::vector<Point2>& pts) {
    std::vector<cv::Point> out;
    for (auto p : pts) out.push_back(px(p));
    return out;
  };
  auto color = [](const std::vector<int>& rgb) { return cv::Scalar(rgb[2], rgb[1], rgb[0]); };
  cv::Mat img(H, W, CV_8UC3, color(world.floor.color_rgb));
  const internal::Scene scene = internal::BuildScene(world);
  const int kFloorShade = 0;
  (void)kFloorShade;
  // Floor-standing prisms, filled; raised prisms (table tops) outlined.
  for (const auto& p : scene.prisms) {
    const auto& sh = scene.shades[p.shade];
    const cv::Scalar c(std::pow(sh.bgr[0], 1 / 2.2) * 255 * 0.8,
                       std::pow(sh.bgr[1], 1 / 2.2) * 255 * 0.8,
                       std::pow(sh.bgr[2], 1 / 2.2) * 255 * 0.8);
    const auto pts = poly(p.poly);
    if (p.zmin > 0.05) {
      cv::polylines(img, pts, true, c, 1, cv::LINE_AA);
    } else {
      cv::fillConvexPoly(img, pts, c, cv::LINE_AA);
    }
  }
  for (const auto& c : scene.circles) {
    const auto& sh = scene.shades[c.shade];
    cv::circle(img, px(c.c), std::max(1, static_cast<int>(std::lround(c.r * s))),
               cv::Scalar(std::pow(sh.bgr[0], 1 / 2.2) * 200, std::pow(sh.bgr[1], 1 / 2.2) * 200,
                          std::pow(sh.bgr[2], 1 / 2.2) * 200),
               cv::FILLED, cv::LINE_AA);
  }
  for (const auto& sq : world.floor_squares) {
    const double h = sq.side_m / 2;
    std::vector<Point2> pts;
    for (auto [x, y] : {std::pair{-h, -h}, {h, -h}, {h, h}, {-h, h}})
      pts.push_back(sq.pose * Point2{x, y});
    cv::fillConvexPoly(img, poly(pts), color(sq.color_rgb), cv::LINE_AA);
  }
  for (const auto& p : world.people) {
    std::vector<cv::Point> loop = poly(p.waypoints);
    cv::polylines(img, loop, true, cv::Scalar(200, 160, 160), 1, cv::LINE_AA);
    cv::circle(img, px(PersonPositionAt(p, options.time_s)),
               std::max(2, static_cast<int>(std::lround(p.radius_m * s))),
               color(p.material.color_rgb), cv::FILLED, cv::LINE_AA);
  }
  if (options.path.size() >= 2) {
    cv::polylines(img, poly(options.path), false, cv::Scalar(0, 140, 255), 2, cv::LINE_AA);
  }
  for (const auto& g : world.goals) {
    const cv::Point c = px(g.position);
    cv::drawMarker(img, c, cv::Scalar(0, 0, 220), cv::MARKER_CROSS, 12, 2);
    cv::putText(img, g.name, c + cv::Point(6, -6), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 160), 1, cv::LINE_AA);
  }
  const Pose2 robot = options.robot ? *options.robot : world.start;
  if (options.camera) {
    // The camera's visible floor: project the image border onto the floor.
    const auto cam = TrueFloorCamera(*options.camera);
    std::vector<Point2> view;
    const int w = cam.width_px, h = cam.height_px;
    std::vector<Point2> border;
    for (int u = 0; u < w; u += 32) border.push_back({double(u), double(h - 1)});
    for (int v = h - 1; v >= 0; v -= 16) border.push_back({double(w - 1), double(v)});
    for (int u = w - 1; u >= 0; u -= 32) border.push_back({double(u), 0.0});
    for (int v = 0; v < h; v += 16) border.push_back({0.0, double(v)});
    for (auto b : border) {
      auto p = camera::PixelToBase(cam, b);
      if (!p) continue;
      Point2 q = *p;
      if (Norm(q) > options.camera->max_range_m) q = q * (options.camera->max_range_m / Norm(q));
      view.push_back(robot * q);
    }
    if (view.size() >= 3) {
      cv::Mat overlay = img.clone();
      std::vector<std::vector<cv::Point>> polys = {poly(view)};
      cv::fillPoly(overlay, polys, cv::Scalar(80, 200, 255), cv::LINE_AA);
      cv::addWeighted(overlay, 0.25, img, 0.75, 0, img);
    }
  }
  std::vector<Point2> fp = floornav::robot::FootprintCorners(options.footprint);
  for (Point2& corner : fp) corner = robot * corner;
  cv::fillConvexPoly(img, poly(fp), cv::Scalar(40, 40, 200), cv::LINE_AA);
  cv::arrowedLine(img, px(robot.translation()), px(robot * Point2{0.5, 0}),
                  cv::Scalar(255, 255, 255), 2, cv::LINE_AA, 0, 0.3);
  return img;
}

}  // namespace floornav::sim
