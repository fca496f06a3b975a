#include "floornav/foxglove/mcap_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <vector>

#include "floornav/foxglove/internal/mcap_bytes.h"

namespace floornav::foxglove {

using mcap::ByteWriter;
using mcap::Op;

Expected<void> Validate(const McapWriterOptions& o) {
  if (o.compression != "zstd" && o.compression != "lz4" && !o.compression.empty()) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "compression must be 'zstd', 'lz4' or '' (none), got '{}'", o.compression);
  }
  if (o.chunk_bytes < 1024 || o.chunk_bytes > (256u << 20)) {
    return MakeError(ErrorCode::kInvalidArgument, "chunk_bytes must be in [1 KiB, 256 MiB]");
  }
  return {};
}

namespace {

struct ChunkIndexEntry {
  std::uint64_t start_ns = 0, end_ns = 0;
  std::uint64_t chunk_offset = 0, chunk_length = 0;
  std::map<std::uint16_t, std::uint64_t> index_offsets;
  std::uint64_t index_length = 0;
  std::uint64_t compressed_size = 0, uncompressed_size = 0;
};

struct Schema {
  std::string name, encoding, data;
};
struct Channel {
  std::uint16_t schema_id = 0;
  std::string topic, encoding;
  std::map<std::string, std::string> metadata;
};

void EncodeSchema(ByteWriter& w, std::uint16_t id, const Schema& s) {
  const auto r = w.BeginRecord(Op::kSchema);
  w.U16(id);
  w.String(s.name);
  w.String(s.encoding);
  w.Bytes32(s.data);
  w.EndRecord(r);
}

void EncodeChannel(ByteWriter& w, std::uint16_t id, const Channel& c) {
  const auto r = w.BeginRecord(Op::kChannel);
  w.U16(id);
  w.U16(c.schema_id);
  w.String(c.topic);
  w.String(c.encoding);
  w.StringMap(c.metadata);
  w.EndRecord(r);
}

}  // namespace

struct McapWriter::Impl {
  std::string path, part_path;
  McapWriterOptions options;
  std::FILE* file = nullptr;
  std::uint64_t offset = 0;    // bytes written to the file
  std::uint32_t data_crc = 0;  // of everything written before DataEnd
  bool failed = false;
  std::optional<Expected<void>> finished;

  std::vector<Schema> schemas;    // id = index + 1
  std::vector<Channel> channels;  // id = index + 1

  // The open chunk: its records (uncompressed) and, per channel, (log time, offset) pairs.
  std::string chunk;
  std::uint64_t chunk_start_ns = ~0ull, chunk_end_ns = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index;

  std::vector<ChunkIndexEntry> chunk_indexes;
  std::uint64_t message_count = 0;
  std::uint64_t start_ns = ~0ull, end_ns = 0;
  std::map<std::uint16_t, std::uint64_t> channel_counts;

  Expected<void> Emit(std::string_view bytes, bool data_section = true) {
    if (failed) return MakeError(ErrorCode::kIo, "{}: an earlier write failed", part_path);
    if (std::fwrite(bytes.data(), 1, bytes.size(), file) != bytes.size()) {
      failed = true;
      return MakeError(ErrorCode::kIo, "{}: write failed", part_path);
    }
    if (data_section) data_crc = mcap::Crc32(data_crc, bytes);
    offset += bytes.size();
    return {};
  }

  Expected<void> FlushChunk();
  Expected<void> WriteSummaryAndFooter();
  Expected<void> Close();
  void Abandon() {
    if (file) std::fclose(file);
    file = nullptr;
    std::error_code ec;
    std::filesystem::remove(part_path, ec);
  }
};

Expected<void> McapWriter::Impl::FlushChunk() {
  if (chunk.empty()) return {};
  auto compressed = mcap::Compress(options.compression, chunk, options.compression_level);
  if (!compressed) return tl::unexpected(compressed.error());
  ChunkIndexEntry entry;
  entry.start_ns = chunk_start_ns;
  entry.end_ns = chunk_end_ns;
  entry.chunk_offset = offset;
  entry.compressed_size = compressed->size();
  entry.uncompressed_size = chunk.size();

  std::string bytes;
  ByteWriter w(bytes);
  const auto r = w.BeginRecord(Op::kChunk);
  w.U64(chunk_start_ns);
  w.U64(chunk_end_ns);
  w.U64(chunk.size());
  w.U32(mcap::Crc32(0, chunk));
  w.String(options.compression);
  w.U64(compressed->size());
  w.Raw(*compressed);
  w.EndRecord(r);
  entry.chunk_length = bytes.size();
  // The message indexes follow the chunk, one per channel, in channel order.
  for (const auto& [channel, records] : chunk_index) {
    entry.index_offsets[channel] = offset + bytes.size();
    const auto m = w.BeginRecord(Op::kMessageIndex);
    w.U16(channel);
    w.U32(static_cast<std::uint32_t>(records.size() * 16));
    for (const auto& [time, at] : records) {
      w.U64(time);
      w.U64(at);
    }
    w.EndRecord(m);
  }
  entry.index_length = bytes.size() - entry.chunk_length;
  if (auto ok = Emit(bytes); !ok) return ok;
  // Handed to the kernel at once: a killed process leaves every closed chunk in PATH.part, which
  // McapReader::OpenUnfinished reads.
  if (std::fflush(file) != 0) {
    failed = true;
    return MakeError(ErrorCode::kIo, "{}: write failed", part_path);
  }
  chunk_indexes.push_back(std::move(entry));
  chunk.clear();
  chunk_index.clear();
  chunk_start_ns = ~0ull;
  chunk_end_ns = 0;
  return {};
}

Expected<void> McapWriter::Impl::WriteSummaryAndFooter() {
  {
    std::string data_end;
    ByteWriter w(data_end);
    const auto r = w.BeginRecord(Op::kDataEnd);
    w.U32(data_crc);
    w.EndRecord(r);
    if (auto ok = Emit(data_end, false); !ok) return ok;
  }
  const std::uint64_t summary_start = offset;
  std::string summary;
  ByteWriter w(summary);
  struct Group {
    Op op;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](Op op, auto&& write_records) {
    const std::uint64_t begin = summary.size();
    write_records();
    if (summary.size() > begin)
      groups.push_back({op, summary_start + begin, summary.size() - begin});
  };
  group(Op::kSchema, [&] {
    for (std::size_t i = 0; i < schemas.size(); ++i) {
      EncodeSchema(w, static_cast<std::uint16_t>(i + 1), schemas[i]);
    }
  });
  group(Op::kChannel, [&] {
    for (std::size_t i = 0; i < channels.size(); ++i) {
      EncodeChannel(w, static_cast<std::uint16_t>(i + 1), channels[i]);
    }
  });
  group(Op::kStatistics, [&] {
    const auto r = w.BeginRecord(Op::kStatistics);
    w.U64(message_count);
    w.U16(static_cast<std::uint16_t>(schemas.size()));
    w.U32(static_cast<std::uint32_t>(channels.size()));
    w.U32(0);  // attachments
    w.U32(0);  // metadata
    w.U32(static_cast<std::uint32_t>(chunk_indexes.size()));
    w.U64(message_count ? start_ns : 0);
    w.U64(message_count ? end_ns : 0);
    w.U32(static_cast<std::uint32_t>(channel_counts.size() * 10));
    for (const auto& [channel, count] : channel_counts) {
      w.U16(channel);
      w.U64(count);
    }
    w.EndRecord(r);
  });
  group(Op::kChunkIndex, [&] {
    for (const auto& c : chunk_indexes) {
      const auto r = w.BeginRecord(Op::kChunkIndex);
      w.U64(c.start_ns);
      w.U64(c.end_ns);
      w.U64(c.chunk_offset);
      w.U64(c.chunk_length);
      w.U32(static_cast<std::uint32_t>(c.index_offsets.size() * 10));
      for (const auto& [channel, at] : c.index_offsets) {
        w.U16(channel);
        w.U64(at);
      }
      w.U64(c.index_length);
      w.String(options.compression);
      w.U64(c.compressed_size);
      w.U64(c.uncompressed_size);
      w.EndRecord(r);
    }
  });
  const std::uint64_t summary_offset_start = summary_start + summary.size();
  for (const auto& g : groups) {
    const auto r = w.BeginRecord(Op::kSummaryOffset);
    w.U8(static_cast<std::uint8_t>(g.op));
    w.U64(g.start);
    w.U64(g.length);
    w.EndRecord(r);
  }
  // The footer; its CRC covers the summary up to and including summary_offset_start.
  w.U8(static_cast<std::uint8_t>(Op::kFooter));
  w.U64(mcap::kFooterContentBytes);
  w.U64(summary_start);
  w.U64(summary_offset_start);
  w.U32(mcap::Crc32(0, summary));
  w.Raw(mcap::kMagic);
  return Emit(summary, false);
}

Expected<void> McapWriter::Impl::Close() {
  if (std::fflush(file) != 0 || ::fsync(fileno(file)) != 0) failed = true;
  if (std::fclose(file) != 0) failed = true;
  file = nullptr;
  if (failed) {
    Abandon();
    return MakeError(ErrorCode::kIo, "{}: flushing the recording failed", part_path);
  }
  std::error_code ec;
  std::filesystem::rename(part_path, path, ec);
  if (ec) {
    Abandon();
    return MakeError(ErrorCode::kIo, "{}: cannot rename the recording into place", path);
  }
  return {};
}

McapWriter::McapWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

McapWriter::~McapWriter() {
  if (!impl_->finished && !impl_->failed) (void)Finish();
  if (impl_->file) impl_->Abandon();
}

Expected<std::unique_ptr<McapWriter>> McapWriter::Open(const std::string& path,
                                                       McapWriterOptions options) {
  if (auto ok = Validate(options); !ok) return tl::unexpected(ok.error());
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->part_path = path + ".part";
  impl->options = std::move(options);
  impl->file = std::fopen(impl->part_path.c_str(), "wb");
  if (!impl->file) return MakeError(ErrorCode::kIo, "{}: cannot create", impl->part_path);
  std::setvbuf(impl->file, nullptr, _IOFBF, 1u << 20);
  std::string head(mcap::kMagic);
  ByteWriter w(head);
  const auto r = w.BeginRecord(Op::kHeader);
  w.String(impl->options.profile);
  w.String(impl->options.library);
  w.EndRecord(r);
  if (auto ok = impl->Emit(head); !ok) {
    impl->Abandon();
    return tl::unexpected(ok.error());
  }
  return std::unique_ptr<McapWriter>(new McapWriter(std::move(impl)));
}

Expected<std::uint16_t> McapWriter::AddSchema(std::string_view name, std::string_view encoding,
                                              std::string_view data) {
  Impl& m = *impl_;
  if (m.finished) return MakeError(ErrorCode::kInvalidArgument, "recording already finished");
  if (m.schemas.size() >= 0xFFFE) return MakeError(ErrorCode::kInvalidArgument, "too many schemas");
  // Schemas and channels go between chunks, so the open chunk is closed first.
  if (auto ok = m.FlushChunk(); !ok) return tl::unexpected(ok.error());
  m.schemas.push_back({std::string(name), std::string(encoding), std::string(data)});
  const auto id = static_cast<std::uint16_t>(m.schemas.size());
  std::string bytes;
  ByteWriter w(bytes);
  EncodeSchema(w, id, m.schemas.back());
  if (auto ok = m.Emit(bytes); !ok) return tl::unexpected(ok.error());
  return id;
}

Expected<std::uint16_t> McapWriter::AddChannel(std::uint16_t schema_id, std::string_view topic,
                                               std::string_view message_encoding,
                                               const std::map<std::string, std::string>& metadata) {
  Impl& m = *impl_;
  if (m.finished) return MakeError(ErrorCode::kInvalidArgument, "recording already finished");
  if (schema_id > m.schemas.size()) {
    return MakeError(ErrorCode::kInvalidArgument, "unknown schema id {}", schema_id);
  }
  if (m.channels.size() >= 0xFFFE)
    return MakeError(ErrorCode::kInvalidArgument, "too many channels");
  if (auto ok = m.FlushChunk(); !ok) return tl::unexpected(ok.error());
  m.channels.push_back({schema_id, std::string(topic), std::string(message_encoding), metadata});
  const auto id = static_cast<std::uint16_t>(m.channels.size());
  std::string bytes;
  ByteWriter w(bytes);
  EncodeChannel(w, id, m.channels.back());
  if (auto ok = m.Emit(bytes); !ok) return tl::unexpected(ok.error());
  return id;
}

Expected<void> McapWriter::Write(std::uint16_t channel_id, std::uint64_t log_time_ns,
                                 std::string_view data, std::uint64_t publish_time_ns) {
  Impl& m = *impl_;
  if (m.finished) return MakeError(ErrorCode::kInvalidArgument, "recording already finished");
  if (channel_id == 0 || channel_id > m.channels.size()) {
    return MakeError(ErrorCode::kInvalidArgument, "unknown channel id {}", channel_id);
  }
  const std::uint64_t count = m.channel_counts[channel_id]++;
  m.chunk_index[channel_id].emplace_back(log_time_ns, m.chunk.size());
  ByteWriter w(m.chunk);
  const auto r = w.BeginRecord(Op::kMessage);
  w.U16(channel_id);
  w.U32(static_cast<std::uint32_t>(count));  // sequence: per channel, wraps
  w.U64(log_time_ns);
  w.U64(publish_time_ns == ~0ull ? log_time_ns : publish_time_ns);
  w.Raw(data);
  w.EndRecord(r);
  m.chunk_start_ns = std::min(m.chunk_start_ns, log_time_ns);
  m.chunk_end_ns = std::max(m.chunk_end_ns, log_time_ns);
  m.start_ns = std::min(m.start_ns, log_time_ns);
  m.end_ns = std::max(m.end_ns, log_time_ns);
  ++m.message_count;
  if (m.chunk.size() >= m.options.chunk_bytes) return m.FlushChunk();
  return {};
}

Expected<void> McapWriter::Finish() {
  Impl& m = *impl_;
  if (m.finished) return *m.finished;
  Expected<void> result = m.FlushChunk();
  if (result) result = m.WriteSummaryAndFooter();
  if (result) {
    result = m.Close();
  } else {
    m.Abandon();
  }
  m.finished = result;
  return result;
}

const std::string& McapWriter::path() const { return impl_->path; }
std::uint64_t McapWriter::bytes_written() const { return impl_->offset + impl_->chunk.size(); }
std::uint64_t McapWriter::message_count() const { return impl_->message_count; }

}  // namespace floornav::foxglove
