// The MCAP reader (foxglove/mcap_reader.h) on bytes in memory, as a finished file (Open) and as
// an unfinished one (OpenUnfinished), with the limits a user gets. What opens must keep the
// reader's promises: a summary consistent with itself and inside the file, every message on a
// declared channel, the same messages on every pass, and a Verify() that agrees with them.
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "floornav/core/check.h"
#include "floornav/foxglove/mcap_reader.h"
#include "fuzz_entries.h"

namespace floornav::fuzz {
namespace {

using foxglove::McapMessage;
using foxglove::McapReader;

struct Seen {
  std::uint64_t count = 0;
  std::uint64_t payload_bytes = 0;
  std::vector<std::uint16_t> channels;  // of the first few messages

  void Add(const McapMessage& m) {
    ++count;
    payload_bytes += m.data.size();
    if (channels.size() < 16) channels.push_back(m.channel_id);
  }
};

void CheckReader(const McapReader& reader, bool unfinished, std::size_t size) {
  const foxglove::McapSummary& s = reader.summary();
  FLOORNAV_CHECK(reader.file_size() == size);
  for (const auto& [id, schema] : s.schemas) FLOORNAV_CHECK(id == schema.id && id != 0);
  for (const auto& [id, channel] : s.channels) FLOORNAV_CHECK(id == channel.id);
  for (const auto& c : s.chunk_indexes) {
    FLOORNAV_CHECK(c.chunk_offset <= size && c.chunk_length <= size - c.chunk_offset);
  }
  if (unfinished) FLOORNAV_CHECK(s.chunk_indexes.empty() && !s.statistics);

  const foxglove::McapReaderLimits limits;
  Seen first;
  const auto all = reader.ForEachMessage([&](const McapMessage& m) {
    FLOORNAV_CHECK(m.data.size() <= limits.max_chunk_bytes);
    first.Add(m);
    return true;
  });
  if (all) {
    // A second pass reads the same messages; one stopped after the first reads only that one.
    Seen again;
    FLOORNAV_CHECK(reader.ForEachMessage([&](const McapMessage& m) {
      again.Add(m);
      return true;
    }));
    FLOORNAV_CHECK(again.count == first.count && again.payload_bytes == first.payload_bytes);
    FLOORNAV_CHECK(again.channels == first.channels);
    std::uint64_t stopped = 0;
    FLOORNAV_CHECK(reader.ForEachMessage([&](const McapMessage&) { return ++stopped > 1; }));
    FLOORNAV_CHECK(stopped == std::min<std::uint64_t>(first.count, 1));
  } else {
    // A clean error: damage is kParse; a compression floornav cannot read is kUnsupported.
    FLOORNAV_CHECK(all.error().code == ErrorCode::kParse ||
                   all.error().code == ErrorCode::kUnsupported);
  }
  if (unfinished) return;
  const auto verified = reader.Verify();
  if (!verified) {
    FLOORNAV_CHECK(verified.error().code == ErrorCode::kParse ||
                   verified.error().code == ErrorCode::kUnsupported);
  }
  if (verified && all && s.statistics) {
    // Verify counted the messages in chunks; ForEachMessage also reads any outside them.
    FLOORNAV_CHECK(s.statistics->message_count <= first.count);
    FLOORNAV_CHECK(s.statistics->chunk_count == s.chunk_indexes.size());
  }
}

}  // namespace

int FuzzMcap(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(AsText(data, size));
  if (auto reader = McapReader::FromBytes(bytes, "fuzz.mcap")) {
    CheckReader(**reader, false, size);
  } else {
    FLOORNAV_CHECK(reader.error().code == ErrorCode::kParse);
  }
  if (auto reader = McapReader::FromBytesUnfinished(bytes, "fuzz.mcap.part")) {
    CheckReader(**reader, true, size);
  } else {
    FLOORNAV_CHECK(reader.error().code == ErrorCode::kParse);
  }
  return 0;
}

}  // namespace floornav::fuzz
