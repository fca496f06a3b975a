// Camera sources for real runs and offline replays: an OpenCV capture (a V4L2 device index or
// a video file) and a sequence of image files. The simulator's camera is sim::Simulator.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "floornav/core/clock.h"
#include "floornav/robot/robot_base.h"

namespace cv {
class VideoCapture;
}

namespace floornav::robot {

class OpenCvCameraSource final : public CameraSource {
 public:
  // `spec`: a device index ("0", "/dev/video0") or a video file path. kNotFound when it cannot
  // be opened. Frames are stamped with `clock`, which must outlive the source.
  static Expected<std::unique_ptr<OpenCvCameraSource>> Open(const std::string& spec,
                                                            const Clock& clock);
  ~OpenCvCameraSource() override;
  Expected<Frame> Capture() override;

 private:
  OpenCvCameraSource(std::unique_ptr<cv::VideoCapture> capture, const Clock& clock,
                     std::string spec);
  std::unique_ptr<cv::VideoCapture> capture_;
  const Clock& clock_;
  std::string spec_;
};

// Plays image files in order; stamps frame i at i * period. kNotFound after the last one, and
// a specific error for an unreadable or wrong-sized image (all frames must share one size).
class ImageSequenceSource final : public CameraSource {
 public:
  ImageSequenceSource(std::vector<std::string> paths, Duration period);
  // Every image file in a folder (png, jpg, jpeg, bmp, ppm), sorted by name.
  static Expected<std::unique_ptr<ImageSequenceSource>> FromFolder(const std::string& folder,
                                                                   Duration period);
  Expected<Frame> Capture() override;
  std::size_t size() const { return paths_.size(); }

 private:
  std::vector<std::string> paths_;
  Duration period_;
  std::size_t next_ = 0;
  int width_ = 0;
  int height_ = 0;
};

}  // namespace floornav::robot
