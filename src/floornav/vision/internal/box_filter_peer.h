// Benchmark peer of FloorSegmenter's classic profiles (vision_bench and its test only): the
// same computation written the straightforward OpenCV way on the same stride grid. The window
// moments come from cv::boxFilter in float over the whole image and are read at the grid's
// nodes (GridAxis), the node statistics are interpolated bilinearly to every pixel, then the
// per-pixel tests and the profile's stages run as in SegmentReference. It keeps no state from
// frame to frame (a fresh FloorSegmenter's first frame computes the same mask).
#pragma once

#include <opencv2/core.hpp>

#include "floornav/core/error.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::vision::internal {

// Errors as SegmentReference; kUnsupported for the learned profile (no moments to compute).
Expected<cv::Mat> SegmentBoxFilterPeer(const cv::Mat& image, const SegmentationOptions& options);

}  // namespace floornav::vision::internal
