// Vote files (FNVOTES1). The CRC would stop the fuzzer at the first changed byte, so each input
// is also tried with its correct CRC appended.
#include <cstring>

#include "floornav/core/check.h"
#include "floornav/mapping/vote_io.h"
#include "fuzz_entries.h"

namespace floornav::fuzz {
namespace {

void Decode(const std::string& bytes) {
  auto grid = mapping::DecodeVotes(bytes, "fuzz.votes");
  if (!grid) return;
  // What a decoded grid encodes decodes again, to the same bytes.
  const std::string encoded = mapping::EncodeVotes(*grid);
  auto again = mapping::DecodeVotes(encoded, "again.votes");
  FLOORNAV_CHECK(again.has_value());
  FLOORNAV_CHECK(mapping::EncodeVotes(*again) == encoded);
}

}  // namespace

int FuzzVotes(const std::uint8_t* data, std::size_t size) {
  std::string bytes(AsText(data, size));
  Decode(bytes);
  const std::uint32_t crc = mapping::VoteFileCrc32(bytes.data(), bytes.size());
  char tail[4];
  std::memcpy(tail, &crc, 4);
  bytes.append(tail, 4);
  Decode(bytes);
  return 0;
}

}  // namespace floornav::fuzz
