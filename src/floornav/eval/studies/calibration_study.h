// Floor calibration on the real chessboard photos: on the same detected corners, the RMS
// reprojection error of floornav's fitted homography against OpenCV's findHomography (least
// squares with its refinement). Boards: vision/floor-chessboards/birdseye (12x12 inner corners,
// a board on a tiled floor seen from ahead) and vision/opencv-chessboards (9x6). These photos
// are not split: the study is reported once.
#pragma once

#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/eval/studies/measurement.h"

namespace floornav::eval::studies {

struct CalibrationStudyInputs {
  std::string data_dir;
  int max_images_per_set = 0;  // 0: every photo
};

Expected<std::vector<Measurement>> RunCalibrationStudy(const CalibrationStudyInputs& inputs,
                                                       const ProgressFn& progress = {});

}  // namespace floornav::eval::studies
