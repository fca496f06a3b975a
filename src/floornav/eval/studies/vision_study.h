// Floor segmentation against the hand-labelled hospital-floor masks: mean floor IoU, precision
// and recall per profile, over all pixels and over the bottom third of the image (the floor in
// front of the robot).
#pragma once

#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/eval/studies/measurement.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::eval::studies {

struct VisionStudyInputs {
  std::string data_dir;               // the shared data folder
  std::vector<int> photos;            // N of vision/hospital-floor/{images,masks}/floorN.png
  std::vector<std::string> profiles;  // empty: every named profile of vision::ProfileNames()
  vision::SegmentationOptions base;   // numeric parameters; the profile is set per run
};

// Each photo segmented by a fresh segmenter (the photos are unrelated: no temporal model).
// Errors: an unreadable photo or mask, a mask of another size, an unknown profile.
Expected<std::vector<Measurement>> RunVisionStudy(const VisionStudyInputs& inputs,
                                                  const ProgressFn& progress = {});

}  // namespace floornav::eval::studies
