#include "floornav/core/image_io.h"

#include <cctype>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "floornav/core/checked.h"
#include "floornav/core/file_util.h"
#include "floornav/core/limits.h"

namespace floornav {

namespace {

std::uint32_t BigEndian32(std::string_view b, std::size_t at) {
  return (static_cast<std::uint32_t>(static_cast<std::uint8_t>(b[at])) << 24) |
         (static_cast<std::uint32_t>(static_cast<std::uint8_t>(b[at + 1])) << 16) |
         (static_cast<std::uint32_t>(static_cast<std::uint8_t>(b[at + 2])) << 8) |
         static_cast<std::uint32_t>(static_cast<std::uint8_t>(b[at + 3]));
}
std::uint32_t BigEndian16(std::string_view b, std::size_t at) {
  return (static_cast<std::uint32_t>(static_cast<std::uint8_t>(b[at])) << 8) |
         static_cast<std::uint32_t>(static_cast<std::uint8_t>(b[at + 1]));
}
std::int32_t LittleEndian32(std::string_view b, std::size_t at) {
  const std::uint32_t v = static_cast<std::uint32_t>(static_cast<std::uint8_t>(b[at])) |
                          (static_cast<std::uint32_t>(static_cast<std::uint8_t>(b[at + 1])) << 8) |
                          (static_cast<std::uint32_t>(static_cast<std::uint8_t>(b[at + 2])) << 16) |
                          (static_cast<std::uint32_t>(static_cast<std::uint8_t>(b[at + 3])) << 24);
  return static_cast<std::int32_t>(v);
}

Expected<ImageHeader> PngHeader(std::string_view b, const std::string& source) {
  // Signature (8), IHDR length (4), "IHDR" (4), width (4), height (4).
  if (b.size() < 24 || b.substr(12, 4) != "IHDR") {
    return MakeError(ErrorCode::kParse, "{}: PNG header is truncated (no IHDR chunk)", source);
  }
  return ImageHeader{"png", BigEndian32(b, 16), BigEndian32(b, 20)};
}

Expected<ImageHeader> JpegHeader(std::string_view b, const std::string& source) {
  std::size_t pos = 2;
  while (pos + 4 <= b.size()) {
    if (static_cast<std::uint8_t>(b[pos]) != 0xFF) break;
    const std::uint8_t marker = static_cast<std::uint8_t>(b[pos + 1]);
    if (marker == 0xFF) {  // fill byte
      ++pos;
      continue;
    }
    if (marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7) || marker == 0x01) {
      pos += 2;
      continue;
    }
    const std::size_t length = BigEndian16(b, pos + 2);
    const bool sof =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof) {
      if (pos + 9 > b.size() || length < 7) break;
      return ImageHeader{"jpeg", BigEndian16(b, pos + 7), BigEndian16(b, pos + 5)};
    }
    if (length < 2) break;
    pos += 2 + length;
  }
  return MakeError(ErrorCode::kParse, "{}: JPEG header has no frame size (SOF marker)", source);
}

Expected<ImageHeader> BmpHeader(std::string_view b, const std::string& source) {
  if (b.size() < 26) return MakeError(ErrorCode::kParse, "{}: BMP header is truncated", source);
  const long long w = LittleEndian32(b, 18);
  const long long h = LittleEndian32(b, 22);
  return ImageHeader{"bmp", w, h < 0 ? -h : h};  // a negative height means top-down rows
}

// The width and height as OpenCV's PNM decoder reads them (which is what it allocates): a
// comment runs from '#' to the next '\n' or '\r', and a number ends at the first non-digit,
// which that decoder consumes whatever it is. So a number must be followed by whitespace here:
// "888#c" would be 888 and a comment to us, but 888 followed by whatever comes after the '#'
// to OpenCV (found by fuzzing: a small image to this check, a gigabyte to the decoder).
Expected<ImageHeader> PnmHeader(std::string_view b, const std::string& source) {
  std::size_t pos = 2;
  long long values[2] = {0, 0};
  for (long long& v : values) {
    while (pos < b.size()) {
      if (b[pos] == '#') {
        while (pos < b.size() && b[pos] != '\n' && b[pos] != '\r') ++pos;
      } else if (std::isspace(static_cast<unsigned char>(b[pos]))) {
        ++pos;
      } else {
        break;
      }
    }
    int digits = 0;
    while (pos < b.size() && b[pos] >= '0' && b[pos] <= '9') {
      if (++digits > 12) break;
      v = v * 10 + (b[pos] - '0');
      ++pos;
    }
    if (digits == 0 || digits > 12) {
      return MakeError(ErrorCode::kParse, "{}: PNM header: bad size", source);
    }
    if (pos < b.size() && !std::isspace(static_cast<unsigned char>(b[pos]))) {
      return MakeError(ErrorCode::kParse,
                       "{}: PNM header: a size must be followed by whitespace, got '{}'", source,
                       std::isprint(static_cast<unsigned char>(b[pos])) ? b[pos] : '?');
    }
  }
  return ImageHeader{"pnm", values[0], values[1]};
}

Expected<std::string> ReadImageFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return MakeError(ErrorCode::kNotFound, "{}: no such image file", path);
  }
  return ReadFile(path);
}

Expected<cv::Mat> ReadAny(const std::string& path) {
  auto bytes = ReadImageFile(path);
  if (!bytes) return tl::unexpected(bytes.error());
  return DecodeImage(*bytes, path, cv::IMREAD_UNCHANGED);
}

}  // namespace

Expected<ImageHeader> ReadImageHeader(std::string_view b, const std::string& source) {
  if (b.size() >= 8 && b.substr(0, 8) == std::string_view("\x89PNG\r\n\x1a\n", 8)) {
    return PngHeader(b, source);
  }
  if (b.size() >= 3 && static_cast<std::uint8_t>(b[0]) == 0xFF &&
      static_cast<std::uint8_t>(b[1]) == 0xD8 && static_cast<std::uint8_t>(b[2]) == 0xFF) {
    return JpegHeader(b, source);
  }
  if (b.size() >= 2 && b[0] == 'B' && b[1] == 'M') return BmpHeader(b, source);
  if (b.size() >= 2 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6') {
    // OpenCV picks its decoder from the bytes, not from this check: a PNM magic number without
    // the whitespace its PNM decoder requires would go to whichever other decoder claims the
    // bytes (its DICOM decoder aborts the process on malformed input).
    if (b.size() < 3 || !std::isspace(static_cast<unsigned char>(b[2]))) {
      return MakeError(ErrorCode::kParse, "{}: PNM header: no whitespace after the magic number",
                       source);
    }
    return PnmHeader(b, source);
  }
  if (b.substr(0, 4) == std::string_view("\x89PNG", 4)) {
    return MakeError(ErrorCode::kParse, "{}: corrupt PNG (bad signature)", source);
  }
  return MakeError(ErrorCode::kUnsupported,
                   "{}: not a PNG, JPEG, BMP or PNM image (unknown or corrupt format)", source);
}

Expected<cv::Mat> DecodeImage(std::string_view bytes, const std::string& source, int flags,
                              long long max_side, std::size_t max_pixels) {
  auto header = ReadImageHeader(bytes, source);
  if (!header) return tl::unexpected(header.error());
  if (auto size = CheckedRasterSize(header->width, header->height, "image", max_side, max_pixels);
      !size) {
    return tl::unexpected(Annotate(size.error(), source));
  }
  if (bytes.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    return MakeError(ErrorCode::kInvalidArgument, "{}: image file larger than 2 GB", source);
  }
  cv::Mat image;
  try {
    const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
    image = cv::imdecode(raw, flags);
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kParse, "{}: cannot decode image: {}", source, e.what());
  }
  if (image.empty()) {
    return MakeError(ErrorCode::kParse, "{}: not a readable image (corrupt or unknown format)",
                     source);
  }
  if (image.total() > max_pixels) {  // a header the decoder did not follow (never trust one)
    return MakeError(ErrorCode::kInvalidArgument,
                     "{}: image area {} x {} exceeds the limit of {} pixels", source, image.cols,
                     image.rows, max_pixels);
  }
  return image;
}

Expected<cv::Mat> DecodeImage(std::string_view bytes, const std::string& source, int flags) {
  return DecodeImage(bytes, source, flags, limits::kMaxImageSidePx, limits::kMaxImagePixels);
}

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
