// The sizes floornav accepts from files and requests (docs/limits.md). Every parser checks its
// input against these before it allocates or converts, so a hostile or damaged file is a clear
// error instead of a huge allocation or an out-of-range cast. The values leave room for every
// real map and camera we know of while keeping one map, one image and its derived buffers well
// inside a 3 GB address space.
#pragma once

#include <cstddef>

namespace floornav::limits {

// Images (camera frames and the image size a camera file declares).
inline constexpr int kMaxImageSidePx = 16384;
inline constexpr std::size_t kMaxImagePixels = std::size_t{1} << 26;  // 67 M (8192 x 8192)

// Occupancy maps (map_server YAML + image, Moving AI .map, rasterised worlds).
inline constexpr int kMaxMapSideCells = 65536;
inline constexpr std::size_t kMaxMapCells = std::size_t{1} << 27;  // 134 M cells
inline constexpr double kMinResolutionM = 1e-3;                    // 1 mm per cell
inline constexpr double kMaxResolutionM = 100.0;
inline constexpr double kMaxMapExtentM = 10000.0;  // width or height of a map in metres

// Any coordinate, pose or origin read from a file or a request (metres, map or world frame).
// With kMinResolutionM it keeps every cell index inside int.
inline constexpr double kMaxCoordinateM = 100000.0;

// Simulated worlds.
inline constexpr double kMaxWorldExtentM = 500.0;           // width or height of the floor's bounds
inline constexpr std::size_t kMaxWorldPrimitives = 100000;  // walls + vertices + objects + ...

// Recordings (robot/recording.h).
inline constexpr int kMaxRecordingFrames = 10'000'000;  // about 11 days at 10 Hz
inline constexpr std::size_t kMaxSonarCount = 64;       // transducers, and readings per frame
inline constexpr double kMaxTimeS = 1e9;                // any time stamp in seconds (~31 years)
inline constexpr double kMaxYawRad = 1000.0;            // an unnormalised heading, radians
inline constexpr double kMaxRangeM = 1000.0;            // a sonar or laser range, metres

// Web requests.
inline constexpr std::size_t kMaxJsonDepth = 32;

}  // namespace floornav::limits
