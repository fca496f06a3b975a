#include "floornav/planning/planning_image.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace floornav::planning {

cv::Mat DrawPlanningImage(const VisibilityPlanner& planner, const mapping::OccupancyGrid& map,
                          const PlanResult* result, const PlanningImageOptions& options) {
  const CSpaceGrid& cs = planner.CSpace();
  const auto& geo = cs.geometry;
  if (geo.width <= 0 || geo.height <= 0) return cv::Mat(1, 1, CV_8UC3, cv::Scalar(128, 128, 128));
  const int longest = std::max(geo.width, geo.height);
  double scale = 1.0;  // image pixels per C-space cell
  if (longest < options.min_side_px) scale = std::ceil(double(options.min_side_px) / longest);
  if (longest * scale > options.max_side_px) scale = double(options.max_side_px) / longest;
  const int w = std::max(1, static_cast<int>(std::lround(geo.width * scale)));
  const int h = std::max(1, static_cast<int>(std::lround(geo.height * scale)));
  cv::Mat base(geo.height, geo.width, CV_8UC3);
  for (int y = 0; y < geo.height; ++y) {
    for (int x = 0; x < geo.width; ++x) {
      const Point2 c = geo.CellCenter({x, y});
      const mapping::CellState s = map.StateAt(c);
      cv::Vec3b color = s == mapping::CellState::kOccupied ? cv::Vec3b(0, 0, 0)
                        : s == mapping::CellState::kFree   ? cv::Vec3b(255, 255, 255)
                                                           : cv::Vec3b(160, 160, 160);
      if (s != mapping::CellState::kOccupied && cs.blocked.at<std::uint8_t>(y, x)) {
        color =
            s == mapping::CellState::kFree ? cv::Vec3b(200, 190, 255) : cv::Vec3b(140, 120, 200);
      }
      base.at<cv::Vec3b>(geo.height - 1 - y, x) = color;
    }
  }
  cv::Mat image;
  cv::resize(base, image, cv::Size(w, h), 0, 0, cv::INTER_NEAREST);
  auto px = [&](Point2 p_map) {
    const double u = (p_map.x - geo.origin.x) / geo.resolution_m * scale;
    const double v = h - (p_map.y - geo.origin.y) / geo.resolution_m * scale;
    return cv::Point(static_cast<int>(std::lround(u * 16)), static_cast<int>(std::lround(v * 16)));
  };
  const int thin = 1;
  if (options.draw_links) {
    const auto links = planner.GraphLinks();
    if (links.size() <= options.max_links) {
      for (const auto& [a, b] : links) {
        cv::line(image, px(a), px(b), cv::Scalar(240, 200, 150), thin, cv::LINE_AA, 4);
      }
    }
  }
  const int node_r = std::max(1, static_cast<int>(std::lround(std::min(scale, 6.0) * 0.4)));
  for (const Point2& n : planner.GraphNodes()) {
    cv::circle(image, px(n), node_r * 16, cv::Scalar(200, 80, 0), cv::FILLED, cv::LINE_AA, 4);
  }
  if (result) {
    const auto& wp = result->path.waypoints;
    const int width_px = std::max(2, w / 300);
    for (std::size_t i = 1; i < wp.size(); ++i) {
      cv::line(image, px(wp[i - 1]), px(wp[i]), cv::Scalar(0, 170, 0), width_px, cv::LINE_AA, 4);
    }
    const int r = std::max(3, w / 150) * 16;
    if (!wp.empty()) {
      cv::circle(image, px(wp.front()), r, cv::Scalar(0, 170, 0), cv::FILLED, cv::LINE_AA, 4);
      cv::circle(image, px(wp.back()), r, cv::Scalar(0, 0, 220), cv::FILLED, cv::LINE_AA, 4);
    }
  }
  return image;
}

}  // namespace floornav::planning
