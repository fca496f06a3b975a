// Camera files: floornav's camera YAML, and the lens imports (ROS ost.yaml, OpenCV
// FileStorage YAML and XML).
#include "floornav/camera/camera_file.h"
#include "floornav/core/check.h"
#include "floornav/core/limits.h"
#include "fuzz_entries.h"

namespace floornav::fuzz {

int FuzzCameraFile(const std::uint8_t* data, std::size_t size) {
  auto file = camera::CameraFileFromYaml(std::string(AsText(data, size)), "fuzz.yaml");
  if (!file) return 0;
  const auto& c = file->camera;
  FLOORNAV_CHECK(c.width_px > 0 && c.width_px <= limits::kMaxImageSidePx);
  FLOORNAV_CHECK(c.height_px > 0 && c.height_px <= limits::kMaxImageSidePx);
  FLOORNAV_CHECK(static_cast<std::size_t>(c.width_px) * static_cast<std::size_t>(c.height_px) <=
                 limits::kMaxImagePixels);
  // A loaded file saves, and what it saves loads again.
  FLOORNAV_CHECK(camera::ValidateCameraFile(*file).has_value());
  auto again = camera::CameraFileFromYaml(camera::CameraFileToYaml(*file), "again.yaml");
  FLOORNAV_CHECK(again.has_value());
  FLOORNAV_CHECK(again->camera.width_px == c.width_px && again->camera.height_px == c.height_px);
  return 0;
}

int FuzzIntrinsics(const std::uint8_t* data, std::size_t size) {
  auto intrinsics = camera::ParseIntrinsics(std::string(AsText(data, size)), "fuzz.yaml");
  if (!intrinsics) return 0;
  FLOORNAV_CHECK(intrinsics->lens.K.allFinite());
  FLOORNAV_CHECK(intrinsics->width_px >= 0 && intrinsics->width_px <= limits::kMaxImageSidePx);
  FLOORNAV_CHECK(intrinsics->height_px >= 0 && intrinsics->height_px <= limits::kMaxImageSidePx);
  return 0;
}

}  // namespace floornav::fuzz
