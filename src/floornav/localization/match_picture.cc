#include "floornav/localization/match_picture.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace floornav::localization {

using mapping::CellState;

cv::Mat DrawMatch(const mapping::OccupancyGrid& global, const std::vector<Segment>& global_segments,
                  const std::vector<Angle>& global_angles, const mapping::OccupancyGrid* local,
                  const Pose2& T_global_local, const LocalizerOptions& options,
                  const PictureOptions& picture) {
  Point2 lo = picture.min_corner, hi = picture.max_corner;
  if (!(hi.x > lo.x && hi.y > lo.y)) {
    lo = global.geometry().origin;
    hi = lo + Point2{global.geometry().width_m(), global.geometry().height_m()};
  }
  const double s = std::clamp(picture.pixels_per_m, 1.0, 200.0);
  const int w = std::clamp(static_cast<int>(std::ceil((hi.x - lo.x) * s)), 1, 4000);
  const int h = std::clamp(static_cast<int>(std::ceil((hi.y - lo.y) * s)), 1, 4000);
  cv::Mat image(h, w, CV_8UC3, cv::Scalar(160, 160, 160));
  auto px = [&](Point2 p) {
    return cv::Point(static_cast<int>(std::lround((p.x - lo.x) * s)),
                     static_cast<int>(std::lround((hi.y - p.y) * s)));
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const Point2 p{lo.x + (x + 0.5) / s, hi.y - (y + 0.5) / s};
      const CellState c = global.StateAt(p);
      const unsigned char v = c == CellState::kFree ? 250 : c == CellState::kOccupied ? 60 : 180;
      image.at<cv::Vec3b>(y, x) = {v, v, v};
    }
  }
  const int thick = std::max(1, static_cast<int>(s / 20));
  for (const Segment& seg : global_segments) {
    cv::line(image, px(seg.start), px(seg.end), cv::Scalar(200, 120, 0), thick, cv::LINE_AA);
  }
  for (const Angle& a : global_angles) {
    cv::circle(image, px(a.vertex), 2 * thick, cv::Scalar(0, 160, 0), -1, cv::LINE_AA);
  }
  if (local) {
    const auto& g = local->geometry();
    for (int y = 0; y < g.height; ++y) {
      for (int x = 0; x < g.width; ++x) {
        if (local->at(x, y) != CellState::kOccupied) continue;
        const cv::Point p = px(T_global_local * g.CellCenter({x, y}));
        if (p.x >= 0 && p.y >= 0 && p.x < w && p.y < h) image.at<cv::Vec3b>(p) = {0, 0, 255};
      }
    }
    const auto local_segments = Vectorize(*local, options);
    for (const Segment& seg : local_segments) {
      cv::line(image, px(T_global_local * seg.start), px(T_global_local * seg.end),
               cv::Scalar(0, 0, 230), thick, cv::LINE_AA);
    }
    // The local map's outline.
    const Point2 corners[4] = {g.origin, g.origin + Point2{g.width_m(), 0},
                               g.origin + Point2{g.width_m(), g.height_m()},
                               g.origin + Point2{0, g.height_m()}};
    for (int k = 0; k < 4; ++k) {
      cv::line(image, px(T_global_local * corners[k]), px(T_global_local * corners[(k + 1) % 4]),
               cv::Scalar(0, 0, 160), 1, cv::LINE_AA);
    }
  }
  return image;
}

}  // namespace floornav::localization
