// The learned profile's segmenter behind FloorSegmenter (vision/*.cc only): a small
// encoder-decoder network (train/floor_segmenter) run by OpenCV's DNN module.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include "floornav/core/error.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::vision::internal {

class LearnedSegmenter {
 public:
  // `options` must be valid and resolved. Loads options.model_path (empty: DefaultFloorModelPath);
  // a missing or unreadable model is kept as the error every Segment returns.
  explicit LearnedSegmenter(const SegmentationOptions& options);

  // Resizes the frame to the network input, runs the network on options.threads threads and
  // scales the floor logits back to the frame: floor where the probability exceeds
  // network_threshold. Same contract as FloorSegmenter::Segment.
  Expected<cv::Mat> Segment(const cv::Mat& image, DebugImages* debug);

 private:
  SegmentationOptions options_;
  Expected<void> status_;
  cv::dnn::Net net_;
  cv::Mat input_, blob_, logits_, mask_;
};

// The floor logit (log-odds) of probability p in (0, 1).
double LogitOf(double p);

}  // namespace floornav::vision::internal
