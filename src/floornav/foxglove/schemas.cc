#include "floornav/foxglove/schemas.h"

#include <map>
#include <nlohmann/json.hpp>

#include "floornav/core/check.h"

namespace floornav::foxglove {
namespace {

using nlohmann::json;

// An object schema whose every property is required (floornav always sends them all).
json Object(std::string title, json properties) {
  json required = json::array();
  for (const auto& [key, value] : properties.items()) required.push_back(key);
  return {{"title", std::move(title)},
          {"type", "object"},
          {"properties", std::move(properties)},
          {"required", std::move(required)}};
}
json Number() { return {{"type", "number"}}; }
json Integer() { return {{"type", "integer"}, {"minimum", 0}}; }
json String() { return {{"type", "string"}}; }
json Bytes() { return {{"type", "string"}, {"contentEncoding", "base64"}}; }
json Boolean() { return {{"type", "boolean"}}; }
json Array(json items) { return {{"type", "array"}, {"items", std::move(items)}}; }
json NumberArray(int size) {
  return {{"type", "array"}, {"items", Number()}, {"minItems", size}, {"maxItems", size}};
}
json Enum(std::string title, int max) {
  return {{"title", std::move(title)}, {"type", "integer"}, {"minimum", 0}, {"maximum", max}};
}
json Time() {
  return Object("time", {{"sec", Integer()},
                         {"nsec", {{"type", "integer"}, {"minimum", 0}, {"maximum", 999999999}}}});
}
json Duration() {
  return Object("duration",
                {{"sec", {{"type", "integer"}}},
                 {"nsec", {{"type", "integer"}, {"minimum", 0}, {"maximum", 999999999}}}});
}
json Vector2() { return Object("foxglove.Vector2", {{"x", Number()}, {"y", Number()}}); }
json Vector3() {
  return Object("foxglove.Vector3", {{"x", Number()}, {"y", Number()}, {"z", Number()}});
}
json Point3() {
  return Object("foxglove.Point3", {{"x", Number()}, {"y", Number()}, {"z", Number()}});
}
json Quaternion() {
  return Object("foxglove.Quaternion",
                {{"x", Number()}, {"y", Number()}, {"z", Number()}, {"w", Number()}});
}
json Pose() {
  return Object("foxglove.Pose", {{"position", Vector3()}, {"orientation", Quaternion()}});
}
json Color() {
  return Object("foxglove.Color",
                {{"r", Number()}, {"g", Number()}, {"b", Number()}, {"a", Number()}});
}

json GridSchema() {
  return Object("foxglove.Grid",
                {{"timestamp", Time()},
                 {"frame_id", String()},
                 {"pose", Pose()},
                 {"column_count", Integer()},
                 {"cell_size", Vector2()},
                 {"row_stride", Integer()},
                 {"cell_stride", Integer()},
                 {"fields", Array(Object("foxglove.PackedElementField",
                                         {{"name", String()},
                                          {"offset", Integer()},
                                          {"type", Enum("foxglove.NumericType", 8)}}))},
                 {"data", Bytes()}});
}

json FrameTransformSchema() {
  return Object("foxglove.FrameTransform", {{"timestamp", Time()},
                                            {"parent_frame_id", String()},
                                            {"child_frame_id", String()},
                                            {"translation", Vector3()},
                                            {"rotation", Quaternion()}});
}

json CompressedImageSchema() {
  return Object(
      "foxglove.CompressedImage",
      {{"timestamp", Time()}, {"frame_id", String()}, {"data", Bytes()}, {"format", String()}});
}

json CameraCalibrationSchema() {
  return Object("foxglove.CameraCalibration", {{"timestamp", Time()},
                                               {"frame_id", String()},
                                               {"width", Integer()},
                                               {"height", Integer()},
                                               {"distortion_model", String()},
                                               {"D", Array(Number())},
                                               {"K", NumberArray(9)},
                                               {"R", NumberArray(9)},
                                               {"P", NumberArray(12)}});
}

json LaserScanSchema() {
  return Object("foxglove.LaserScan", {{"timestamp", Time()},
                                       {"frame_id", String()},
                                       {"pose", Pose()},
                                       {"start_angle", Number()},
                                       {"end_angle", Number()},
                                       {"ranges", Array(Number())},
                                       {"intensities", Array(Number())}});
}

json SceneUpdateSchema() {
  const json line = Object("foxglove.LinePrimitive", {{"type", Enum("foxglove.LineType", 2)},
                                                      {"pose", Pose()},
                                                      {"thickness", Number()},
                                                      {"scale_invariant", Boolean()},
                                                      {"points", Array(Point3())},
                                                      {"color", Color()},
                                                      {"colors", Array(Color())},
                                                      {"indices", Array(Integer())}});
  const json cube =
      Object("foxglove.CubePrimitive", {{"pose", Pose()}, {"size", Vector3()}, {"color", Color()}});
  const json sphere = Object("foxglove.SpherePrimitive",
                             {{"pose", Pose()}, {"size", Vector3()}, {"color", Color()}});
  // Primitive kinds floornav never sends are arrays of objects it leaves empty.
  const json other = Array({{"type", "object"}});
  const json entity =
      Object("foxglove.SceneEntity",
             {{"timestamp", Time()},
              {"frame_id", String()},
              {"id", String()},
              {"lifetime", Duration()},
              {"frame_locked", Boolean()},
              {"metadata",
               Array(Object("foxglove.KeyValuePair", {{"key", String()}, {"value", String()}}))},
              {"arrows", other},
              {"cubes", Array(cube)},
              {"spheres", Array(sphere)},
              {"cylinders", other},
              {"lines", Array(line)},
              {"triangles", other},
              {"texts", other},
              {"models", other}});
  const json deletion =
      Object("foxglove.SceneEntityDeletion", {{"timestamp", Time()},
                                              {"type", Enum("foxglove.SceneEntityDeletionType", 1)},
                                              {"id", String()}});
  return Object("foxglove.SceneUpdate",
                {{"deletions", Array(deletion)}, {"entities", Array(entity)}});
}

json LogSchema() {
  return Object("foxglove.Log", {{"timestamp", Time()},
                                 {"level", Enum("foxglove.LogLevel", 5)},
                                 {"message", String()},
                                 {"name", String()},
                                 {"file", String()},
                                 {"line", Integer()}});
}

json PoseInFrameSchema() {
  return Object("foxglove.PoseInFrame",
                {{"timestamp", Time()}, {"frame_id", String()}, {"pose", Pose()}});
}

const std::map<std::string, std::string, std::less<>>& AllSchemas() {
  static const auto* schemas = new std::map<std::string, std::string, std::less<>>{
      {std::string(kGrid), GridSchema().dump()},
      {std::string(kFrameTransform), FrameTransformSchema().dump()},
      {std::string(kCompressedImage), CompressedImageSchema().dump()},
      {std::string(kCameraCalibration), CameraCalibrationSchema().dump()},
      {std::string(kLaserScan), LaserScanSchema().dump()},
      {std::string(kSceneUpdate), SceneUpdateSchema().dump()},
      {std::string(kLog), LogSchema().dump()},
      {std::string(kPoseInFrame), PoseInFrameSchema().dump()},
  };
  return *schemas;
}

}  // namespace

const std::string& JsonSchema(std::string_view schema_name) {
  const auto& all = AllSchemas();
  const auto it = all.find(schema_name);
  FLOORNAV_CHECK_MSG(it != all.end(), "no JSON schema for this name");
  return it->second;
}

}  // namespace floornav::foxglove
