#include "floornav/robot/camera_sources.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <opencv2/videoio.hpp>

#include "floornav/core/image_io.h"

namespace floornav::robot {
namespace fs = std::filesystem;

OpenCvCameraSource::OpenCvCameraSource(std::unique_ptr<cv::VideoCapture> capture,
                                       const Clock& clock, std::string spec)
    : capture_(std::move(capture)), clock_(clock), spec_(std::move(spec)) {}

OpenCvCameraSource::~OpenCvCameraSource() = default;

Expected<std::unique_ptr<OpenCvCameraSource>> OpenCvCameraSource::Open(const std::string& spec,
                                                                       const Clock& clock) {
  auto capture = std::make_unique<cv::VideoCapture>();
  const bool is_index = !spec.empty() && std::all_of(spec.begin(), spec.end(), ::isdigit);
  try {
    if (is_index) {
      capture->open(std::stoi(spec), cv::CAP_ANY);
    } else {
      std::error_code ec;
      if (!fs::exists(spec, ec)) {
        return MakeError(ErrorCode::kNotFound, "{}: no such camera device or video file", spec);
      }
      capture->open(spec, cv::CAP_ANY);
    }
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kIo, "{}: cannot open camera: {}", spec, e.what());
  }
  if (!capture->isOpened()) {
    return MakeError(ErrorCode::kNotFound, "{}: cannot open as a camera or video", spec);
  }
  return std::unique_ptr<OpenCvCameraSource>(
      new OpenCvCameraSource(std::move(capture), clock, spec));
}

Expected<Frame> OpenCvCameraSource::Capture() {
  cv::Mat image;
  if (!capture_->read(image) || image.empty()) {
    return MakeError(ErrorCode::kNotFound, "{}: no more frames", spec_);
  }
  auto bgr = ToBgr8(image, spec_);
  if (!bgr) return tl::unexpected(bgr.error());
  return Frame{clock_.Now(), bgr->clone()};
}

ImageSequenceSource::ImageSequenceSource(std::vector<std::string> paths, Duration period)
    : paths_(std::move(paths)), period_(period) {}

Expected<std::unique_ptr<ImageSequenceSource>> ImageSequenceSource::FromFolder(
    const std::string& folder, Duration period) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    return MakeError(ErrorCode::kNotFound, "{}: no such folder", folder);
  }
  std::vector<std::string> paths;
  for (const auto& entry : fs::directory_iterator(folder)) {
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".ppm") {
      paths.push_back(entry.path().string());
    }
  }
  if (paths.empty()) return MakeError(ErrorCode::kNotFound, "{}: no images in folder", folder);
  std::sort(paths.begin(), paths.end());
  return std::make_unique<ImageSequenceSource>(std::move(paths), period);
}

Expected<Frame> ImageSequenceSource::Capture() {
  if (next_ >= paths_.size()) return MakeError(ErrorCode::kNotFound, "end of image sequence");
  const std::size_t index = next_++;
  auto image = ReadColorImage(paths_[index]);
  if (!image) return tl::unexpected(image.error());
  if (width_ == 0) {
    width_ = image->cols;
    height_ = image->rows;
  } else if (image->cols != width_ || image->rows != height_) {
    return MakeError(ErrorCode::kInvalidArgument, "{}: image is {}x{}, earlier frames {}x{}",
                     paths_[index], image->cols, image->rows, width_, height_);
  }
  return Frame{period_ * static_cast<long>(index), *image};
}

}  // namespace floornav::robot
