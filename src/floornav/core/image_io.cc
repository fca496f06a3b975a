#include "floornav/core/image_io.h"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "floornav/core/file_util.h"

namespace floornav {

namespace {
Expected<cv::Mat> ReadAny(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return MakeError(ErrorCode::kNotFound, "{}: no such image file", path);
  }
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kParse, "{}: cannot decode image: {}", path, e.what());
  }
  if (image.empty()) {
    return MakeError(ErrorCode::kParse, "{}: not a readable image (corrupt or unknown format)",
                     path);
  }
  return image;
}
}  // namespace

Expected<cv::Mat> ToBgr8(const cv::Mat& image, const std::string& what) {
  if (image.empty()) return MakeError(ErrorCode::kInvalidArgument, "{}: empty image", what);
  cv::Mat eight;
  if (image.depth() == CV_8U) {
    eight = image;
  } else if (image.depth() == CV_16U) {
    image.convertTo(eight, CV_8U, 1.0 / 257.0);
  } else {
    return MakeError(ErrorCode::kUnsupported, "{}: unsupported pixel depth (need 8 or 16 bit)",
                     what);
  }
  cv::Mat bgr;
  switch (eight.channels()) {
    case 1:
      cv::cvtColor(eight, bgr, cv::COLOR_GRAY2BGR);
      break;
    case 3:
      bgr = eight;
      break;
    case 4:
      cv::cvtColor(eight, bgr, cv::COLOR_BGRA2BGR);
      break;
    default:
      return MakeError(ErrorCode::kUnsupported, "{}: unsupported channel count {}", what,
                       eight.channels());
  }
  return bgr;
}

Expected<cv::Mat> ReadColorImage(const std::string& path) {
  auto image = ReadAny(path);
  if (!image) return image;
  return ToBgr8(*image, path);
}

Expected<cv::Mat> ReadGrayImage(const std::string& path) {
  auto image = ReadAny(path);
  if (!image) return image;
  if (image->channels() != 1) {
    return MakeError(ErrorCode::kUnsupported, "{}: expected a single-channel image, got {}", path,
                     image->channels());
  }
  if (image->depth() == CV_16U) {
    cv::Mat eight;
    image->convertTo(eight, CV_8U, 1.0 / 257.0);
    return eight;
  }
  if (image->depth() != CV_8U) {
    return MakeError(ErrorCode::kUnsupported, "{}: unsupported pixel depth", path);
  }
  return *image;
}

Expected<void> WriteImageAtomic(const std::string& path, const cv::Mat& image) {
  if (image.empty()) return MakeError(ErrorCode::kInvalidArgument, "{}: empty image", path);
  return WriteViaTempFile(path, [&](const std::string& temp) {
    try {
      return cv::imwrite(temp, image);
    } catch (const cv::Exception&) {
      return false;
    }
  });
}

}  // namespace floornav
