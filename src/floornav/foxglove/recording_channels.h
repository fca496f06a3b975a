// The raw inputs of a run in an MCAP file, beside the view channels of bridge.h: what a replay
// needs to re-run the pipeline, the same content as a recording folder
// (docs/recording-format.md), on floornav's own channels (JSON with a JSON Schema):
//
//   /floornav/recording   the header (recording.json's object), once, before any frame
//   /camera/image         a camera image, lossless: foxglove.CompressedImage, format "png"
//                         (the view channel of bridge.h: one image serves the viewer and the
//                         replay; it carries JPEG only in files recorded without the inputs)
//   /floornav/labels      its ground-truth labels (simulator, optional), the same way
//   /floornav/frame       the frame's line (frames.jsonl's object), after its images
//
// A frame line's "image" and "labels" name the topic of its images, which are the last messages
// on those topics before the line (the writer writes them in that order, in one chunk stream).
// The reader also takes files whose lossless images are on /floornav/camera_raw (beside a JPEG
// /camera/image), the layout of the first MCAP recordings.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "floornav/core/error.h"

namespace floornav::foxglove {

inline constexpr std::string_view kRecordingTopic = "/floornav/recording";
inline constexpr std::string_view kCameraImageTopic = "/camera/image";
inline constexpr std::string_view kLegacyRawImageTopic = "/floornav/camera_raw";  // read only
inline constexpr std::string_view kLabelsTopic = "/floornav/labels";
inline constexpr std::string_view kFrameTopic = "/floornav/frame";

inline constexpr std::string_view kRecordingHeaderSchema = "floornav.RecordingHeader";
inline constexpr std::string_view kRecordedFrameSchema = "floornav.RecordedFrame";

struct InputTopic {
  std::string_view topic;
  std::string_view schema_name;
};
// The input channels in the order a recorder declares them (after Topics(); the camera image
// is Topics()' /camera/image).
const std::vector<InputTopic>& InputTopics();

// The JSON Schema of an input channel's schema name (the Foxglove one for the images).
const std::string& InputSchema(std::string_view schema_name);

// PNG bytes of an 8-bit image (lossless: a replay decodes exactly the recorded pixels). kIo when
// OpenCV cannot encode it, kInvalidArgument for an empty image.
Expected<std::string> EncodePng(const cv::Mat& image);

// The image bytes of a foxglove.CompressedImage message (base64 `data` decoded) and its format.
// kParse naming `where` for malformed JSON, a missing field or bad base64.
struct CompressedImageBytes {
  std::string format;
  std::string data;
};
Expected<CompressedImageBytes> DecodeCompressedImage(std::string_view json,
                                                     const std::string& where);

}  // namespace floornav::foxglove
