// McapWriter: writes an MCAP file (mcap.dev/spec) that viewers can seek in: messages in
// compressed chunks, a message index after each chunk, and a summary section (schemas,
// channels, statistics, chunk indexes) with summary offsets and CRCs.
//
//   auto writer = McapWriter::Open("run.mcap", {});
//   const auto schema = (*writer)->AddSchema("foxglove.Log", "jsonschema", schema_json);
//   const auto channel = (*writer)->AddChannel(*schema, "/status", "json");
//   (*writer)->Write(*channel, log_time_ns, payload);
//   (*writer)->Finish();   // or let the destructor finish it
//
// Atomic: the file is written as PATH.part and renamed to PATH by Finish(), so PATH only ever
// holds a complete, indexed file. Each chunk is flushed to the file when it closes, so a process
// killed before Finish() leaves PATH.part with every closed chunk (no summary):
// McapReader::OpenUnfinished reads it. Not thread-safe: one writer per thread (McapRecorder in
// bridge.h adds a lock).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "floornav/core/config.h"
#include "floornav/core/error.h"

namespace floornav::foxglove {

struct McapWriterOptions {
  std::string compression = "zstd";    // "zstd", "lz4" or "" (none)
  int compression_level = 1;           // zstd 1 and lz4 0 favour speed (JPEGs compress little)
  std::size_t chunk_bytes = 1u << 20;  // a chunk is closed once its records reach this size
  std::string profile;                 // the header's profile ("" for floornav's JSON)
  std::string library = "floornav";
};
Expected<void> Validate(const McapWriterOptions& o);

template <class V>
void VisitFields(McapWriterOptions& o, V& v) {
  v("compression", o.compression);
  v("compression_level", o.compression_level);
  v("chunk_bytes", o.chunk_bytes);
}

class McapWriter {
 public:
  // Creates PATH.part and writes the header. Errors: kInvalidArgument (options), kIo.
  static Expected<std::unique_ptr<McapWriter>> Open(const std::string& path,
                                                    McapWriterOptions options = {});
  // Finishes the file when Finish() was not called and nothing failed; removes the partial
  // file after a failed write.
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Ids start at 1 (0 means "no schema"). Errors: kIo, kInvalidArgument after Finish().
  Expected<std::uint16_t> AddSchema(std::string_view name, std::string_view encoding,
                                    std::string_view data);
  Expected<std::uint16_t> AddChannel(std::uint16_t schema_id, std::string_view topic,
                                     std::string_view message_encoding,
                                     const std::map<std::string, std::string>& metadata = {});
  // One message; log_time_ns is when it was logged (nanoseconds; floornav: session time).
  // publish_time_ns defaults to log_time_ns. kInvalidArgument for an unknown channel.
  Expected<void> Write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::string_view data,
                       std::uint64_t publish_time_ns = ~0ull);
  // Closes the last chunk, writes the summary and footer, flushes, renames PATH.part to PATH.
  // Idempotent; a second call returns the first one's result.
  Expected<void> Finish();

  const std::string& path() const;
  std::uint64_t bytes_written() const;  // so far, the partial file included
  std::uint64_t message_count() const;

  struct Impl;

 private:
  explicit McapWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace floornav::foxglove
