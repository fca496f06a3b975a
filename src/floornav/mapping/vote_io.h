// Lossless save of a vote grid's raw votes (to resume a mapping run), written atomically.
//
// Format "FNVOTES1" (little-endian): magic, a header with the VoteGridOptions and anchor, the
// tile count, then per tile its (tx, ty) and tile_size^2 int8 votes, then a CRC-32 of all that
// precedes. Loading checks the magic, the options, the sizes and the CRC: a truncated or
// corrupt file is an error (kParse), never a half grid.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "floornav/core/error.h"
#include "floornav/mapping/vote_grid.h"

namespace floornav::mapping {

Expected<void> SaveVotes(const VoteGrid& grid, const std::string& path);
Expected<VoteGrid> LoadVotes(const std::string& path);

// The same as bytes (for tests and the web).
std::string EncodeVotes(const VoteGrid& grid);
// Limits: resolution limits::kMinResolutionM..kMaxResolutionM, anchor within kMaxCoordinateM,
// tile indices within VoteGrid::kMaxTileIndex; the tile count must match the file's size.
Expected<VoteGrid> DecodeVotes(const std::string& bytes, const std::string& source);
// The file's trailing checksum (CRC-32, IEEE) of everything before it.
std::uint32_t VoteFileCrc32(const char* data, std::size_t n);

}  // namespace floornav::mapping
