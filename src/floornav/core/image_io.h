// Reading and writing images with clear errors. Every module that takes a picture from a user
// goes through ReadColorImage, so a corrupt, empty, 16-bit or alpha image is handled the same
// way everywhere.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "floornav/core/error.h"

namespace floornav {

// Reads any image file as 8-bit BGR (CV_8UC3). Grayscale is expanded, alpha dropped, 16-bit
// scaled to 8 bits. Errors: kNotFound, kParse (corrupt or not an image).
Expected<cv::Mat> ReadColorImage(const std::string& path);
// Reads an 8-bit single-channel image (masks, label images, PGM maps) without conversion of
// its values; a colour image is refused with kUnsupported.
Expected<cv::Mat> ReadGrayImage(const std::string& path);
// Converts any 8/16-bit, 1/3/4-channel image to 8-bit BGR; kUnsupported for other depths.
Expected<cv::Mat> ToBgr8(const cv::Mat& image, const std::string& what);
// Writes atomically; the format follows the extension (.png, .pgm, .jpg).
Expected<void> WriteImageAtomic(const std::string& path, const cv::Mat& image);

}  // namespace floornav
