// A precomputed whole-image lookup: for every pixel, the floor point it sees in base_link, or
// "invalid" for pixels on or above the horizon (and beyond a range limit, where one pixel
// spans metres of floor). Built once per calibration for the vision and mapping hot paths.
#pragma once

#include <opencv2/core.hpp>
#include <optional>

#include "floornav/camera/floor_camera.h"
#include "floornav/core/geometry.h"

namespace floornav::camera {

struct FloorLookup {
  int width_px = 0;
  int height_px = 0;
  // CV_32FC2, height x width: (x, y) in base_link metres; (0, 0) where invalid.
  cv::Mat base_xy;
  // CV_8U, height x width: 255 where the pixel sees the floor within range, 0 otherwise.
  cv::Mat valid;

  bool IsValid(int u, int v) const { return valid.at<std::uint8_t>(v, u) != 0; }
  // nullopt outside the image or where invalid.
  std::optional<Point2> At(int u, int v) const {
    if (u < 0 || v < 0 || u >= width_px || v >= height_px || !IsValid(u, v)) return std::nullopt;
    const cv::Vec2f p = base_xy.at<cv::Vec2f>(v, u);
    return Point2{p[0], p[1]};
  }
};

// Same results as PixelToBase at every pixel centre (lens model included), then limited to
// floor points within max_range_m of the base_link origin.
FloorLookup BuildFloorLookup(const FloorCamera& camera, double max_range_m = 100.0);

}  // namespace floornav::camera
