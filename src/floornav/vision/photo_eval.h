// Scoring segmentation profiles on labelled photos and simulator frames (the learned profile's
// tests and the floornav_vision_figures program; not part of the vision library).
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::vision {

// The photo numbers of one half ("tune" or "validation") of hospital_floor in eval/splits.yaml
// (ranges like 1-10 expanded). kNotFound / kParse naming the file.
Expected<std::vector<int>> HospitalFloorSplit(const std::filesystem::path& splits_yaml,
                                              const std::string& half);

struct LabelledImage {
  std::string name;
  cv::Mat bgr;    // CV_8UC3
  cv::Mat truth;  // CV_8UC1, 255 floor
};

// hospital-floor/images/floorN.png with masks/floorN.png for each N. kNotFound naming a file.
Expected<std::vector<LabelledImage>> LoadHospitalPhotos(const std::filesystem::path& folder,
                                                        const std::vector<int>& numbers);
// floornav_sim_frames output: NNNNN.png with NNNNN_mask.png, in name order.
Expected<std::vector<LabelledImage>> LoadSimFrames(const std::filesystem::path& folder);

// Per-image mean scores over all pixels and over the bottom third of the image (the floor just
// ahead of the bumper).
struct ProfileFigures {
  MaskScore all;
  MaskScore bottom_third;
  int images = 0;
};
// Each image with a fresh segmenter (the images are unrelated). Errors from Segment.
Expected<ProfileFigures> ScoreProfile(const SegmentationOptions& options,
                                      const std::vector<LabelledImage>& images);

}  // namespace floornav::vision
