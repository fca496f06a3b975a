// The fast segmenter behind FloorSegmenter (vision/*.cc only).
#pragma once

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/vision/floor_segmenter.h"
#include "floornav/vision/internal/stages.h"

namespace floornav::vision::internal {

// Node positions of one image axis (0, k, 2k, ..., n - 1) and, per pixel, the node to its
// left and the bilinear weight of the node to its right.
struct GridAxis {
  std::vector<int> nodes;
  std::vector<int> left;
  std::vector<float> weight;
  void Build(int n_px, int stride_px);
};

class FastSegmenter {
 public:
  // `options` must be valid and resolved (ResolveProfile).
  explicit FastSegmenter(const SegmentationOptions& options);
  Expected<cv::Mat> Segment(const cv::Mat& image, DebugImages* debug);
  void Reset() { have_previous_ = false; }

 private:
  // Per-thread buffers: column sums of the centred powers v, v^2, v^3, v^4 per channel.
  struct Worker {
    std::array<std::vector<std::int32_t>, 9> sums123;
    // v^4 sums: exact in 32 bits for windows up to 15 rows, doubles (also exact) beyond.
    std::array<std::vector<std::uint32_t>, 3> sums4_u32;
    std::array<std::vector<double>, 3> sums4_f64;
    // Window sums of v..v^4 at the nodes of one row.
    std::array<std::vector<double>, 4> node_sums;
    // 7-row windows: sums of v..v^4 (v^4 as uint32 bits) over the lower three rows of the
    // node row before (set 1 - cur) and of this one (set cur), per channel.
    std::array<std::array<std::array<std::vector<std::int32_t>, 4>, 3>, 2> lower;
    // 4-column block sums of the stride-4 node pass.
    std::array<std::vector<std::int32_t>, 3> block_i32;
    std::vector<double> block_f64;
  };

  void Resize(cv::Size working);
  void NodeRows(int j_begin, int j_end, Worker& worker);
  void ExpandNodeRows(int j_begin, int j_end);
  void PixelRows(int y_begin, int y_end, float l_ref, float h_ref, bool use_hue);
  void FillDebug(const cv::Mat& input, const cv::Rect& patch, float l_ref, float h_ref,
                 DebugImages& debug);
  template <class F>
  void Parallel(int n, F&& body);

  SegmentationOptions options_;
  cv::Size size_;
  GridAxis ax_, ay_;
  cv::Mat work_;
  cv::Mat planes_[3];
  std::vector<cv::Mat> full_planes_;  // full-resolution planes before a 2x downsample
  std::vector<Worker> workers_;
  // Node statistics, row-major (ny x nx), per channel: mean, moment, normalised moment.
  std::array<std::vector<float>, 3> node_mu_;
  std::array<std::vector<double>, 3> node_m_;
  // Node rows interpolated along x: per node row, 6 rows of width W (mu_bgr, mn_bgr).
  cv::Mat expanded_;
  cv::Mat mask_, scratch_, bins_;
  ColourModelBuffers model_buffers_;
  // Rows of the colour model's strips: the paper's test is needed only there.
  int model_floor_y_ = 0, model_top_end_y_ = 0;
  bool have_previous_ = false, previous_use_hue_ = false;
  double previous_l_ = 0.0, previous_cos_ = 1.0, previous_sin_ = 0.0;
};

}  // namespace floornav::vision::internal
