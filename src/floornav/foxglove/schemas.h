// JSON Schemas of the Foxglove well-known message types floornav publishes (docs.foxglove.dev
// "Schemas"), for channels with message encoding "json" and schema encoding "jsonschema".
// Bytes fields are base64 strings ("contentEncoding": "base64"), enums are their numbers,
// times are {sec, nsec}.
#pragma once

#include <string>
#include <string_view>

namespace floornav::foxglove {

inline constexpr std::string_view kGrid = "foxglove.Grid";
inline constexpr std::string_view kFrameTransform = "foxglove.FrameTransform";
inline constexpr std::string_view kCompressedImage = "foxglove.CompressedImage";
inline constexpr std::string_view kCameraCalibration = "foxglove.CameraCalibration";
inline constexpr std::string_view kLaserScan = "foxglove.LaserScan";
inline constexpr std::string_view kSceneUpdate = "foxglove.SceneUpdate";
inline constexpr std::string_view kLog = "foxglove.Log";
inline constexpr std::string_view kPoseInFrame = "foxglove.PoseInFrame";

// The schema of one of the names above, as JSON text; FLOORNAV_CHECK for any other name.
const std::string& JsonSchema(std::string_view schema_name);

}  // namespace floornav::foxglove
