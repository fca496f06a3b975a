#include "floornav/foxglove/recording_channels.h"

#include <array>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "floornav/core/check.h"
#include "floornav/foxglove/schemas.h"

namespace floornav::foxglove {
namespace {

using nlohmann::json;

json Pose() {
  return {{"type", "array"}, {"items", {{"type", "number"}}}, {"minItems", 3}, {"maxItems", 3}};
}

// recording.json (docs/recording-format.md); the camera's own fields are left open.
json HeaderSchema() {
  return {{"title", kRecordingHeaderSchema},
          {"type", "object"},
          {"properties",
           {{"format_version", {{"type", "integer"}}},
            {"source", {{"type", "string"}}},
            {"world", {{"type", "string"}}},
            {"camera", {{"type", "object"}}},
            {"camera_options_yaml", {{"type", "string"}}},
            {"sonar_poses", {{"type", "array"}, {"items", Pose()}}},
            {"sonar_max_range_m", {{"type", "number"}}}}},
          {"required", {"format_version", "camera", "sonar_poses"}}};
}

// One line of frames.jsonl; "image" and "labels" name the topics of its images.
json FrameSchema() {
  json command = {
      {"type", "array"}, {"items", {{"type", "number"}}}, {"minItems", 2}, {"maxItems", 2}};
  return {{"title", kRecordedFrameSchema},
          {"type", "object"},
          {"properties",
           {{"index", {{"type", "integer"}, {"minimum", 0}}},
            {"time_s", {{"type", "number"}}},
            {"true_pose", Pose()},
            {"odom_pose", Pose()},
            {"sonar_ranges_m", {{"type", "array"}, {"items", {{"type", "number"}}}}},
            {"image", {{"type", "string"}}},
            {"labels", {{"type", "string"}}},
            {"collisions", {{"type", "integer"}}},
            {"command", command}}},
          {"required", {"index", "time_s", "odom_pose"}}};
}

// Standard base64 (RFC 4648) with padding; false for any other character or a bad length.
bool DecodeBase64(std::string_view text, std::string& out) {
  static const std::array<int, 256> value = [] {
    std::array<int, 256> v{};
    v.fill(-1);
    const std::string_view alphabet =
        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for (std::size_t i = 0; i < alphabet.size(); ++i)
      v[static_cast<unsigned char>(alphabet[i])] = static_cast<int>(i);
    return v;
  }();
  if (text.size() % 4 != 0) return false;
  out.clear();
  out.reserve(text.size() / 4 * 3);
  for (std::size_t i = 0; i < text.size(); i += 4) {
    int quad[4];
    int padding = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = text[i + k];
      if (c == '=' && i + 4 == text.size() && k >= 2) {
        quad[k] = 0;
        ++padding;
        continue;
      }
      if (padding > 0) return false;  // data after '='
      quad[k] = value[static_cast<unsigned char>(c)];
      if (quad[k] < 0) return false;
    }
    const std::uint32_t n =
        (static_cast<std::uint32_t>(quad[0]) << 18) | (static_cast<std::uint32_t>(quad[1]) << 12) |
        (static_cast<std::uint32_t>(quad[2]) << 6) | static_cast<std::uint32_t>(quad[3]);
    out.push_back(static_cast<char>(n >> 16));
    if (padding < 2) out.push_back(static_cast<char>((n >> 8) & 0xFF));
    if (padding < 1) out.push_back(static_cast<char>(n & 0xFF));
  }
  return true;
}

}  // namespace

const std::vector<InputTopic>& InputTopics() {
  static const std::vector<InputTopic> topics = {
      {kRecordingTopic, kRecordingHeaderSchema},
      {kLabelsTopic, kCompressedImage},
      {kFrameTopic, kRecordedFrameSchema},
  };
  return topics;
}

const std::string& InputSchema(std::string_view schema_name) {
  static const std::string header = HeaderSchema().dump();
  static const std::string frame = FrameSchema().dump();
  if (schema_name == kRecordingHeaderSchema) return header;
  if (schema_name == kRecordedFrameSchema) return frame;
  return JsonSchema(schema_name);
}

Expected<std::string> EncodePng(const cv::Mat& image) {
  if (image.empty()) return MakeError(ErrorCode::kInvalidArgument, "PNG of an empty image");
  std::vector<uchar> bytes;
  try {
    if (!cv::imencode(".png", image, bytes)) {
      return MakeError(ErrorCode::kIo, "PNG encoding failed");
    }
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kIo, "PNG encoding failed: {}", e.what());
  }
  return std::string(bytes.begin(), bytes.end());
}

Expected<CompressedImageBytes> DecodeCompressedImage(std::string_view text,
                                                     const std::string& where) {
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("data") || !j["data"].is_string() || !j.contains("format") ||
      !j["format"].is_string()) {
    return MakeError(ErrorCode::kParse,
                     "{}: not a foxglove.CompressedImage (JSON object with string data, format)",
                     where);
  }
  CompressedImageBytes out;
  out.format = j["format"].get<std::string>();
  if (!DecodeBase64(j["data"].get_ref<const std::string&>(), out.data)) {
    return MakeError(ErrorCode::kParse, "{}: its data is not base64", where);
  }
  return out;
}

}  // namespace floornav::foxglove
