// Map files: the map_server YAML, and the map image (PGM P2/P5, PNG, BMP, JPEG) under each mode.
#include <opencv2/core.hpp>

#include "floornav/core/check.h"
#include "floornav/core/limits.h"
#include "floornav/mapping/map_io.h"
#include "fuzz_entries.h"

namespace floornav::fuzz {
namespace {

// What a loaded grid promises.
void CheckGrid(const mapping::OccupancyGrid& grid) {
  FLOORNAV_CHECK(Validate(grid.geometry()).has_value());
  FLOORNAV_CHECK(grid.width() > 0 && grid.height() > 0);
  FLOORNAV_CHECK(grid.cells().size() ==
                 static_cast<std::size_t>(grid.width()) * static_cast<std::size_t>(grid.height()));
  FLOORNAV_CHECK(grid.cells().size() <= limits::kMaxMapCells);
  FLOORNAV_CHECK(grid.geometry().width_m() <= limits::kMaxMapExtentM &&
                 grid.geometry().height_m() <= limits::kMaxMapExtentM);
}

}  // namespace

int FuzzMapYaml(const std::uint8_t* data, std::size_t size) {
  auto meta = mapping::ParseRosMapYaml(std::string(AsText(data, size)), "fuzz.yaml");
  if (!meta) return 0;
  FLOORNAV_CHECK(meta->resolution_m >= limits::kMinResolutionM &&
                 meta->resolution_m <= limits::kMaxResolutionM);
  FLOORNAV_CHECK(meta->free_thresh <= meta->occupied_thresh);
  // A tiny image the YAML's pair keys may or may not describe.
  static const std::string kPgm =
      std::string("P5 3 2 255\n") + std::string("\x00\xcd\xfe\x00\xcd\xfe", 6);
  if (auto grid = mapping::DecodeRosMapImage(*meta, kPgm, "fuzz.pgm", "fuzz.yaml")) {
    CheckGrid(*grid);
  }
  return 0;
}

int FuzzMapImage(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  // The first byte picks the YAML's mode, negate and the image's file extension.
  const std::uint8_t pick = data[0];
  mapping::RosMapMetadata meta;
  static const char* kModes[] = {"trinary", "scale", "raw"};
  static const char* kNames[] = {"fuzz.pgm", "fuzz.png", "fuzz.bmp", "fuzz.jpg"};
  meta.mode = kModes[pick % 3];
  meta.negate = (pick >> 2) & 1;
  const std::string_view bytes = AsText(data + 1, size - 1);
  if (auto grid = mapping::DecodeRosMapImage(meta, bytes, kNames[(pick >> 3) % 4], "fuzz.yaml")) {
    CheckGrid(*grid);
  }
  if (auto pgm = mapping::DecodePgm(std::string(bytes), "fuzz.pgm")) {
    FLOORNAV_CHECK(pgm->type() == CV_8UC1 && !pgm->empty());
    FLOORNAV_CHECK(pgm->total() <= limits::kMaxMapCells);
    // What EncodePgm writes decodes to the same pixels.
    auto again = mapping::DecodePgm(mapping::EncodePgm(*pgm), "again.pgm");
    FLOORNAV_CHECK(again.has_value());
    FLOORNAV_CHECK(cv::countNonZero(*again != *pgm) == 0);
  }
  return 0;
}

}  // namespace floornav::fuzz
