// McapReader: reads and checks an MCAP file (mcap.dev/spec). Every length in the file is
// bounded by the bytes that hold it and by ReaderLimits, so a damaged or hostile file is an
// error (kParse), never a crash, an endless loop or a huge allocation.
//
//   auto reader = McapReader::Open("run.mcap");
//   for (const auto& [id, channel] : (*reader)->summary().channels) ...
//   (*reader)->ForEachMessage([](const McapMessage& m) { ...; return true; });
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "floornav/core/error.h"

namespace floornav::foxglove {

struct McapReaderLimits {
  std::uint64_t max_chunk_bytes = 256ull << 20;  // uncompressed
  std::uint64_t max_summary_bytes = 64ull << 20;
  std::uint64_t max_record_bytes = 256ull << 20;  // any record read outside a chunk
};

struct McapSchema {
  std::uint16_t id = 0;
  std::string name, encoding, data;
};
struct McapChannel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};
struct McapChunkIndex {
  std::uint64_t message_start_ns = 0, message_end_ns = 0;
  std::uint64_t chunk_offset = 0, chunk_length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0, uncompressed_size = 0;
};
struct McapStatistics {
  std::uint64_t message_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_ns = 0, message_end_ns = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};
// The summary section (empty maps when the file has none).
struct McapSummary {
  std::string profile, library;  // from the header
  std::map<std::uint16_t, McapSchema> schemas;
  std::map<std::uint16_t, McapChannel> channels;
  std::vector<McapChunkIndex> chunk_indexes;
  std::optional<McapStatistics> statistics;
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>>
      summary_offsets;  // op -> start, length
};

struct McapMessage {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0, publish_time_ns = 0;
  std::string_view data;  // valid during the callback only
};

class McapReader {
 public:
  // Reads the magic, header, footer and summary section and checks the summary CRC. Errors:
  // kNotFound, kIo, kParse (not MCAP, truncated, CRC mismatch, lengths out of bounds).
  static Expected<std::unique_ptr<McapReader>> Open(const std::string& path,
                                                    McapReaderLimits limits = {});
  // A file without its summary and footer (a recording whose process was killed: PATH.part):
  // the header, then every record that is whole, up to the first one cut short. summary() holds
  // the schemas and channels found there (no indexes, no statistics); Verify() does not apply.
  static Expected<std::unique_ptr<McapReader>> OpenUnfinished(const std::string& path,
                                                              McapReaderLimits limits = {});
  // Open and OpenUnfinished on a file already in memory (`bytes`, held by the reader); `name`
  // stands for the path in error messages. Same checks and errors, without kNotFound and kIo.
  static Expected<std::unique_ptr<McapReader>> FromBytes(std::string bytes, std::string name,
                                                         McapReaderLimits limits = {});
  static Expected<std::unique_ptr<McapReader>> FromBytesUnfinished(std::string bytes,
                                                                   std::string name,
                                                                   McapReaderLimits limits = {});
  ~McapReader();

  const McapSummary& summary() const;
  std::uint64_t file_size() const;

  // Every message in file order (chunks decompressed one at a time, their CRCs checked);
  // stops early when `on_message` returns false. Channels must be declared before use.
  Expected<void> ForEachMessage(const std::function<bool(const McapMessage&)>& on_message) const;
  // Reads the whole file and checks everything a viewer relies on: the data section CRC, every
  // chunk's CRC and size, every message index entry pointing at a message of its channel and
  // time, the chunk indexes and statistics agreeing with the data. kParse names the first fault.
  Expected<void> Verify() const;

  struct Impl;

 private:
  explicit McapReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace floornav::foxglove
