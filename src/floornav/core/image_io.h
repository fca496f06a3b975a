// Reading and writing images with clear errors. Every module that takes a picture from a user
// goes through ReadColorImage, so a corrupt, empty, 16-bit or alpha image is handled the same
// way everywhere.
#pragma once

#include <cstddef>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>

#include "floornav/core/error.h"

namespace floornav {

// The size an image file's header declares, read without decoding: PNG (IHDR), JPEG (the
// first SOF marker), BMP and PNM (P1..P6). kUnsupported for other formats, kParse for a
// truncated or inconsistent header.
struct ImageHeader {
  std::string format;  // "png", "jpeg", "bmp", "pnm"
  long long width = 0;
  long long height = 0;
};
Expected<ImageHeader> ReadImageHeader(std::string_view bytes, const std::string& source);
// Decodes image bytes with cv::imdecode (`flags` as for imread) after checking the header's
// size against limits::kMaxImageSidePx / kMaxImagePixels (or the given limits), so a header
// claiming a huge image is refused before anything is allocated. Errors name `source`.
Expected<cv::Mat> DecodeImage(std::string_view bytes, const std::string& source, int flags,
                              long long max_side, std::size_t max_pixels);
Expected<cv::Mat> DecodeImage(std::string_view bytes, const std::string& source, int flags);

// Reads any image file as 8-bit BGR (CV_8UC3). Grayscale is expanded, alpha dropped, 16-bit
// scaled to 8 bits. Errors: kNotFound, kParse (corrupt or not an image), kInvalidArgument (larger
// than the limits of core/limits.h), kUnsupported (not PNG, JPEG, BMP or PNM).
Expected<cv::Mat> ReadColorImage(const std::string& path);
// Reads an 8-bit single-channel image (masks, label images, PGM maps) without conversion of
// its values; a colour image is refused with kUnsupported.
Expected<cv::Mat> ReadGrayImage(const std::string& path);
// Converts any 8/16-bit, 1/3/4-channel image to 8-bit BGR; kUnsupported for other depths.
Expected<cv::Mat> ToBgr8(const cv::Mat& image, const std::string& what);
// Writes atomically; the format follows the extension (.png, .pgm, .jpg).
Expected<void> WriteImageAtomic(const std::string& path, const cv::Mat& image);

}  // namespace floornav
