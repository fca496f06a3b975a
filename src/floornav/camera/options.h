// The camera module's options: the `camera` section of the floornav configuration.
#pragma once

#include "floornav/camera/calibration.h"
#include "floornav/camera/camera_file.h"
#include "floornav/camera/square_detector.h"

namespace floornav::camera {

struct CameraOptions {
  SquareDetectorOptions square;
  Phase1Options phase1;
  Phase2Options phase2;
  CameraFileOptions file;
  double lookup_max_range_m = 100.0;  // FloorLookup range limit
};

template <class V>
void VisitFields(CameraOptions& o, V& v) {
  v("square", o.square);
  v("phase1", o.phase1);
  v("phase2", o.phase2);
  v("file", o.file);
  v("lookup_max_range_m", o.lookup_max_range_m);
}

inline Expected<void> Validate(const CameraOptions& o) {
  if (!(o.lookup_max_range_m > 0)) {
    return MakeError(ErrorCode::kConfig, "lookup_max_range_m must be > 0, got {}",
                     o.lookup_max_range_m);
  }
  return {};
}

}  // namespace floornav::camera
