#include "floornav/mapping/map_image.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "floornav/core/image_io.h"

namespace floornav::mapping {

namespace {

const cv::Vec3b kFree(235, 235, 235);
const cv::Vec3b kObstacle(20, 20, 20);
const cv::Vec3b kUnknown(110, 110, 110);
const cv::Vec3b kUnallocated(150, 150, 150);

cv::Point ToPixel(const GridGeometry& g, int scale, Point2 p) {
  const Point2 q = MapToImagePixel(g, scale, p);
  // Clamp far-off points so OpenCV's drawing stays in int range.
  const double lim = 1e6;
  return {static_cast<int>(std::lround(std::clamp(q.x, -lim, lim))),
          static_cast<int>(std::lround(std::clamp(q.y, -lim, lim)))};
}

void DrawTrajectory(cv::Mat& img, const GridGeometry& g, int scale, const std::vector<Pose2>& poses,
                    const cv::Scalar& colour) {
  std::vector<cv::Point> pts;
  pts.reserve(poses.size());
  for (const auto& p : poses) {
    if (IsFinite(p)) pts.push_back(ToPixel(g, scale, p.translation()));
  }
  if (pts.size() >= 2) {
    cv::polylines(img, pts, false, colour, std::max(1, scale / 2), cv::LINE_AA);
  } else if (pts.size() == 1) {
    cv::circle(img, pts[0], std::max(1, scale), colour, cv::FILLED, cv::LINE_AA);
  }
}

void DrawExtras(cv::Mat& img, const GridGeometry& g, const MapDrawing& d, int scale) {
  DrawTrajectory(img, g, scale, d.true_trajectory, cv::Scalar(40, 170, 40));
  DrawTrajectory(img, g, scale, d.estimated_trajectory, cv::Scalar(40, 40, 220));
  std::vector<cv::Point> path;
  for (const auto& p : d.path) {
    if (IsFinite(p)) path.push_back(ToPixel(g, scale, p));
  }
  if (path.size() >= 2) {
    cv::polylines(img, path, false, cv::Scalar(220, 120, 20), std::max(1, scale / 2), cv::LINE_AA);
  }
  const int cross = std::max(3, 3 * scale);
  for (const auto& goal : d.goals) {
    if (!IsFinite(goal)) continue;
    const cv::Point c = ToPixel(g, scale, goal);
    cv::line(img, c + cv::Point(-cross, -cross), c + cv::Point(cross, cross),
             cv::Scalar(200, 40, 200), std::max(1, scale / 2), cv::LINE_AA);
    cv::line(img, c + cv::Point(-cross, cross), c + cv::Point(cross, -cross),
             cv::Scalar(200, 40, 200), std::max(1, scale / 2), cv::LINE_AA);
  }
  if (d.robot && IsFinite(*d.robot)) {
    const cv::Point c = ToPixel(g, scale, d.robot->translation());
    const double r_m = std::isfinite(d.robot_radius_m) && d.robot_radius_m > 0
                           ? d.robot_radius_m
                           : MapDrawing{}.robot_radius_m;
    const int r = std::max(2, static_cast<int>(std::lround(r_m / g.resolution_m * scale)));
    cv::circle(img, c, r, cv::Scalar(0, 140, 255), std::max(1, scale / 2), cv::LINE_AA);
    const Point2 tip = d.robot->translation() +
                       r_m * Point2{std::cos(d.robot->yaw_rad), std::sin(d.robot->yaw_rad)};
    cv::line(img, c, ToPixel(g, scale, tip), cv::Scalar(0, 140, 255), std::max(1, scale / 2),
             cv::LINE_AA);
  }
}

int ClampScale(int scale) { return std::clamp(scale, 1, 16); }

}  // namespace

Point2 MapToImagePixel(const GridGeometry& g, int scale, Point2 p) {
  return {(p.x - g.origin.x) / g.resolution_m * scale,
          (g.height - (p.y - g.origin.y) / g.resolution_m) * scale};
}

cv::Mat RenderMapImage(const OccupancyGrid& grid, const MapDrawing& extras) {
  const int scale = ClampScale(extras.scale);
  cv::Mat small(std::max(1, grid.height()), std::max(1, grid.width()), CV_8UC3, kUnknown);
  for (int y = 0; y < grid.height(); ++y) {
    cv::Vec3b* row = small.ptr<cv::Vec3b>(grid.height() - 1 - y);
    for (int x = 0; x < grid.width(); ++x) {
      switch (grid.at(x, y)) {
        case CellState::kFree:
          row[x] = kFree;
          break;
        case CellState::kOccupied:
          row[x] = kObstacle;
          break;
        case CellState::kUnknown:
          break;
      }
    }
  }
  cv::Mat img;
  cv::resize(small, img, {}, scale, scale, cv::INTER_NEAREST);
  DrawExtras(img, grid.geometry(), extras, scale);
  return img;
}

cv::Mat RenderVoteGridImage(const VoteGrid& grid, const MapDrawing& extras) {
  const int scale = ClampScale(extras.scale);
  const CellBounds b = grid.AllocatedBounds();
  const OccupancyGrid occ = grid.ToOccupancyGrid(b);
  cv::Mat small(std::max(1, occ.height()), std::max(1, occ.width()), CV_8UC3, kUnallocated);
  for (int y = 0; y < occ.height(); ++y) {
    cv::Vec3b* row = small.ptr<cv::Vec3b>(occ.height() - 1 - y);
    for (int x = 0; x < occ.width(); ++x) {
      const CellIndex c{b.min_x + x, b.min_y + y};
      switch (occ.at(x, y)) {
        case CellState::kFree:
          row[x] = kFree;
          break;
        case CellState::kOccupied:
          row[x] = kObstacle;
          break;
        case CellState::kUnknown:
          row[x] = grid.IsAllocated(c) ? kUnknown : kUnallocated;
          break;
      }
    }
  }
  cv::Mat img;
  cv::resize(small, img, {}, scale, scale, cv::INTER_NEAREST);
  DrawExtras(img, occ.geometry(), extras, scale);
  return img;
}

Expected<void> SaveMapImage(const cv::Mat& picture, const std::string& path) {
  if (picture.empty()) return MakeError(ErrorCode::kInvalidArgument, "{}: empty picture", path);
  return WriteImageAtomic(path, picture);
}

}  // namespace floornav::mapping
