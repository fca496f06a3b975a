// Benchmark peer of FrameIntegrator (mapping_bench and its test only): the same votes computed
// the straightforward pixel-driven way with a precomputed lookup table. The constructor
// projects every pixel once (its floor point in base_link, or none beyond the range); a frame
// then walks each image column bottom-up to its obstacle foot (the same run-length rule),
// marks the map cell of every floor pixel below its column's foot (row by row, in the table's
// order) in a bitmap around the robot, and votes each marked cell free once and each foot cell
// occupied once.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "floornav/camera/floor_camera.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/frame_integrator.h"
#include "floornav/mapping/vote_grid.h"

namespace floornav::mapping::internal {

class LutIntegratorPeer {
 public:
  // `options` as FrameIntegrator's (valid); `resolution_m` the vote grid's.
  LutIntegratorPeer(const camera::FloorCamera& camera, const FrameIntegratorOptions& options,
                    double resolution_m);

  // `mask` of the camera's size, CV_8UC1 (>= 128 floor); `grid` of the peer's resolution.
  void Integrate(const cv::Mat& mask, const Pose2& T_map_base, VoteGrid& grid) const;

 private:
  // The foot row of column u (-1: none; height: blind), as FrameIntegrator::FindFeet.
  int FootOf(const cv::Mat& mask, int u) const;

  FrameIntegratorOptions options_;
  double resolution_m_;
  int width_ = 0, height_ = 0;
  int top_row_ = 0;  // the first row with a floor point in range
  // Floor point (base_link) of pixel (u, v) at [v * width + u]; NaN beyond the range.
  std::vector<float> base_x_, base_y_;
};

}  // namespace floornav::mapping::internal
