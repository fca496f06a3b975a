// Lossless save of a vote grid's raw votes (to resume a mapping run), written atomically.
//
// Format "FNVOTES1" (little-endian): magic, a header with the VoteGridOptions and anchor, the
// tile count, then per tile its (tx, ty) and tile_size^2 int8 votes, then a CRC-32 of all that
// precedes. Loading checks the magic, the options, the sizes and the CRC: a truncated or
// corrupt file is an error (kParse), never a half grid.
#pragma once

#include <string>

#include "floornav/core/error.h"
#include "floornav/mapping/vote_grid.h"

namespace floornav::mapping {

Expected<void> SaveVotes(const VoteGrid& grid, const std::string& path);
Expected<VoteGrid> LoadVotes(const std::string& path);

// The same as bytes (for tests and the web).
std::string EncodeVotes(const VoteGrid& grid);
Expected<VoteGrid> DecodeVotes(const std::string& bytes, const std::string& source);

}  // namespace floornav::mapping
