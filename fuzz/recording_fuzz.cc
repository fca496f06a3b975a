// Recording header and frame lines (robot/recording.h): what parses is within the limits, stays
// inside the recording folder, and writes back to a line that parses to the same frame.
#include <cmath>
#include <filesystem>
#include <string>

#include "floornav/core/check.h"
#include "floornav/core/limits.h"
#include "floornav/robot/recording.h"
#include "fuzz_entries.h"

namespace floornav::fuzz {
namespace {

void CheckFrame(const robot::RecordedFrame& f) {
  FLOORNAV_CHECK(f.index >= 0 && f.index <= limits::kMaxRecordingFrames);
  FLOORNAV_CHECK(std::abs(f.odom_pose.x) <= limits::kMaxCoordinateM);
  FLOORNAV_CHECK(std::abs(f.odom_pose.y) <= limits::kMaxCoordinateM);
  FLOORNAV_CHECK(f.sonar_ranges_m.size() <= limits::kMaxSonarCount);
  auto again = robot::FrameFromJson(robot::FrameToJson(f), "again");
  FLOORNAV_CHECK(again.has_value());
  FLOORNAV_CHECK(again->index == f.index && again->odom_pose == f.odom_pose);
  FLOORNAV_CHECK(again->sonar_ranges_m == f.sonar_ranges_m && again->image == f.image);
  if (!robot::CheckInsideRecording(f, "frames.jsonl:1")) return;
  for (const std::string& path : {f.image, f.labels}) {
    const std::filesystem::path p(path);
    FLOORNAV_CHECK(!p.is_absolute());
    for (const auto& part : p) FLOORNAV_CHECK(part != "..");
  }
}

}  // namespace

// The first byte chooses the parser: even a frame line, odd a header.
int FuzzRecording(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(AsText(data + 1, size - 1));
  if (data[0] % 2 == 0) {
    if (auto f = robot::FrameFromJson(text, "frames.jsonl:1")) CheckFrame(*f);
    return 0;
  }
  auto h = robot::HeaderFromJson(text, "recording.json");
  if (!h) return 0;
  FLOORNAV_CHECK(h->camera.width_px <= limits::kMaxImageSidePx);
  FLOORNAV_CHECK(h->sonar_poses.size() <= limits::kMaxSonarCount);
  FLOORNAV_CHECK(robot::HeaderFromJson(robot::HeaderToJson(*h), "again").has_value());
  return 0;
}

}  // namespace floornav::fuzz
