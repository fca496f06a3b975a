#include "floornav/foxglove/mcap_reader.h"

#include <algorithm>
#include <fstream>
#include <set>

#include "floornav/foxglove/internal/mcap_bytes.h"

namespace floornav::foxglove {

using mcap::ByteReader;
using mcap::Op;

namespace {

// Shortcuts for the many "read a field or return its error" steps.
#define FLOORNAV_MCAP_TRY(var, expr) \
  auto var = (expr);                 \
  if (!var) return tl::unexpected(var.error())

Expected<McapSchema> ParseSchema(std::string_view content) {
  ByteReader r(content);
  McapSchema s;
  FLOORNAV_MCAP_TRY(id, r.U16());
  FLOORNAV_MCAP_TRY(name, r.String());
  FLOORNAV_MCAP_TRY(encoding, r.String());
  FLOORNAV_MCAP_TRY(data, r.String());
  if (*id == 0) return MakeError(ErrorCode::kParse, "schema id 0 is reserved");
  return McapSchema{*id, std::string(*name), std::string(*encoding), std::string(*data)};
}

Expected<McapChannel> ParseChannel(std::string_view content) {
  ByteReader r(content);
  FLOORNAV_MCAP_TRY(id, r.U16());
  FLOORNAV_MCAP_TRY(schema, r.U16());
  FLOORNAV_MCAP_TRY(topic, r.String());
  FLOORNAV_MCAP_TRY(encoding, r.String());
  FLOORNAV_MCAP_TRY(metadata, r.StringMap());
  return McapChannel{*id, *schema, std::string(*topic), std::string(*encoding),
                     std::move(*metadata)};
}

Expected<McapMessage> ParseMessage(std::string_view content) {
  ByteReader r(content);
  FLOORNAV_MCAP_TRY(channel, r.U16());
  FLOORNAV_MCAP_TRY(sequence, r.U32());
  FLOORNAV_MCAP_TRY(log_time, r.U64());
  FLOORNAV_MCAP_TRY(publish_time, r.U64());
  return McapMessage{*channel, *sequence, *log_time, *publish_time, r.Rest()};
}

Expected<McapChunkIndex> ParseChunkIndex(std::string_view content) {
  ByteReader r(content);
  McapChunkIndex c;
  FLOORNAV_MCAP_TRY(start, r.U64());
  FLOORNAV_MCAP_TRY(end, r.U64());
  FLOORNAV_MCAP_TRY(offset, r.U64());
  FLOORNAV_MCAP_TRY(length, r.U64());
  FLOORNAV_MCAP_TRY(map_bytes, r.U32());
  FLOORNAV_MCAP_TRY(map, r.Bytes(*map_bytes));
  ByteReader m(*map);
  while (m.remaining() > 0) {
    FLOORNAV_MCAP_TRY(channel, m.U16());
    FLOORNAV_MCAP_TRY(at, m.U64());
    c.message_index_offsets[*channel] = *at;
  }
  FLOORNAV_MCAP_TRY(index_length, r.U64());
  FLOORNAV_MCAP_TRY(compression, r.String());
  FLOORNAV_MCAP_TRY(compressed, r.U64());
  FLOORNAV_MCAP_TRY(uncompressed, r.U64());
  c.message_start_ns = *start;
  c.message_end_ns = *end;
  c.chunk_offset = *offset;
  c.chunk_length = *length;
  c.message_index_length = *index_length;
  c.compression = std::string(*compression);
  c.compressed_size = *compressed;
  c.uncompressed_size = *uncompressed;
  return c;
}

Expected<McapStatistics> ParseStatistics(std::string_view content) {
  ByteReader r(content);
  McapStatistics s;
  FLOORNAV_MCAP_TRY(messages, r.U64());
  FLOORNAV_MCAP_TRY(schemas, r.U16());
  FLOORNAV_MCAP_TRY(channels, r.U32());
  FLOORNAV_MCAP_TRY(attachments, r.U32());
  FLOORNAV_MCAP_TRY(metadata, r.U32());
  FLOORNAV_MCAP_TRY(chunks, r.U32());
  FLOORNAV_MCAP_TRY(start, r.U64());
  FLOORNAV_MCAP_TRY(end, r.U64());
  FLOORNAV_MCAP_TRY(map_bytes, r.U32());
  FLOORNAV_MCAP_TRY(map, r.Bytes(*map_bytes));
  ByteReader m(*map);
  while (m.remaining() > 0) {
    FLOORNAV_MCAP_TRY(channel, m.U16());
    FLOORNAV_MCAP_TRY(count, m.U64());
    s.channel_message_counts[*channel] = *count;
  }
  (void)schemas, (void)channels, (void)attachments, (void)metadata;
  s.message_count = *messages;
  s.chunk_count = *chunks;
  s.message_start_ns = *start;
  s.message_end_ns = *end;
  return s;
}

// A chunk record's fields and its records, decompressed and checked against its CRC.
struct Chunk {
  std::uint64_t start_ns = 0, end_ns = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::string records;
};

Expected<Chunk> ParseChunk(std::string_view content, const McapReaderLimits& limits) {
  ByteReader r(content);
  FLOORNAV_MCAP_TRY(start, r.U64());
  FLOORNAV_MCAP_TRY(end, r.U64());
  FLOORNAV_MCAP_TRY(size, r.U64());
  FLOORNAV_MCAP_TRY(crc, r.U32());
  FLOORNAV_MCAP_TRY(compression, r.String());
  FLOORNAV_MCAP_TRY(compressed_size, r.U64());
  FLOORNAV_MCAP_TRY(compressed, r.Bytes(*compressed_size));
  if (*size > limits.max_chunk_bytes) {
    return MakeError(ErrorCode::kParse, "chunk of {} bytes exceeds the limit of {}", *size,
                     limits.max_chunk_bytes);
  }
  FLOORNAV_MCAP_TRY(records, mcap::Decompress(*compression, *compressed, *size));
  if (*crc != 0 && mcap::Crc32(0, *records) != *crc) {
    return MakeError(ErrorCode::kParse, "chunk CRC mismatch");
  }
  return Chunk{*start, *end, std::string(*compression), *compressed_size, std::move(*records)};
}

#undef FLOORNAV_MCAP_TRY

}  // namespace

struct McapReader::Impl {
  std::string path;
  McapReaderLimits limits;
  mutable std::ifstream file;
  // The whole file when it was handed over in memory (FromBytes); `file` is unused then.
  std::string bytes;
  bool in_memory = false;
  std::uint64_t size = 0;
  std::uint64_t footer_offset = 0;
  McapSummary summary;

  // Exactly `length` bytes at `offset`, bounded by the file and `max` (kParse otherwise).
  Expected<std::string> ReadAt(std::uint64_t offset, std::uint64_t length,
                               std::uint64_t max) const {
    if (offset > size || length > size - offset) {
      return MakeError(ErrorCode::kParse, "{}: {} bytes at offset {} run past the end ({} bytes)",
                       path, length, offset, size);
    }
    if (length > max) {
      return MakeError(ErrorCode::kParse, "{}: a record of {} bytes exceeds the limit of {}", path,
                       length, max);
    }
    if (in_memory) return bytes.substr(offset, length);
    std::string out(length, '\0');
    file.clear();
    file.seekg(static_cast<std::streamoff>(offset));
    file.read(out.data(), static_cast<std::streamsize>(length));
    if (!file) return MakeError(ErrorCode::kIo, "{}: read failed at offset {}", path, offset);
    return out;
  }

  // The record starting at `offset` (its prefix and content), bounded by `end`.
  Expected<std::pair<Op, std::string>> RecordAt(std::uint64_t offset, std::uint64_t end) const {
    if (offset > end || end - offset < mcap::kRecordPrefixBytes) {
      return MakeError(ErrorCode::kParse, "{}: truncated record at offset {}", path, offset);
    }
    auto prefix = ReadAt(offset, mcap::kRecordPrefixBytes, mcap::kRecordPrefixBytes);
    if (!prefix) return tl::unexpected(prefix.error());
    ByteReader r(*prefix);
    const auto op = static_cast<Op>(*r.U8());
    const std::uint64_t length = *r.U64();
    if (length > end - offset - mcap::kRecordPrefixBytes) {
      return MakeError(ErrorCode::kParse, "{}: record at offset {} runs past its section", path,
                       offset);
    }
    auto content = ReadAt(offset + mcap::kRecordPrefixBytes, length, limits.max_record_bytes);
    if (!content) return tl::unexpected(content.error());
    return std::make_pair(op, std::move(*content));
  }

  // The magic and the header record; the offset after it.
  Expected<std::uint64_t> ReadHeader();
  Expected<void> ReadHeaderAndFooter();
  // An unfinished file: the data section ends before the first record cut short (or at DataEnd);
  // the schemas and channels are taken from the data section.
  Expected<void> FindDataEnd(std::uint64_t offset);
  // What every way of opening reads once the bytes are at hand: a finished file's header and
  // footer, or an unfinished one's header and data section.
  Expected<void> ReadStructure(bool unfinished) {
    if (!unfinished) return ReadHeaderAndFooter();
    auto data_start = ReadHeader();
    if (!data_start) return tl::unexpected(data_start.error());
    return FindDataEnd(*data_start);
  }
  Expected<void> ReadSummary(std::uint64_t start, std::uint64_t offsets_start, std::uint32_t crc);
  // Walks the data section: every record outside chunks, then each chunk's records.
  Expected<void> Scan(
      const std::function<Expected<bool>(std::uint64_t offset, Op op, std::string_view content)>&
          on_record) const;
};

Expected<std::uint64_t> McapReader::Impl::ReadHeader() {
  if (size < mcap::kMagic.size() + mcap::kRecordPrefixBytes)
    return MakeError(ErrorCode::kParse, "{}: too short for MCAP", path);
  auto head = ReadAt(0, mcap::kMagic.size(), 64);
  if (!head) return tl::unexpected(head.error());
  if (*head != mcap::kMagic) return MakeError(ErrorCode::kParse, "{}: not an MCAP file", path);
  auto header = RecordAt(mcap::kMagic.size(), size);
  if (!header) return tl::unexpected(header.error());
  if (header->first != Op::kHeader) {
    return MakeError(ErrorCode::kParse, "{}: the first record is not a header", path);
  }
  ByteReader hr(header->second);
  auto profile = hr.String();
  auto library = profile ? hr.String() : profile;
  if (!library) return tl::unexpected(Annotate(library.error(), path + ": header"));
  summary.profile = std::string(*profile);
  summary.library = std::string(*library);
  return mcap::kMagic.size() + mcap::kRecordPrefixBytes + header->second.size();
}

Expected<void> McapReader::Impl::ReadHeaderAndFooter() {
  const std::uint64_t min_size =
      2 * mcap::kMagic.size() + 2 * mcap::kRecordPrefixBytes + mcap::kFooterContentBytes;
  if (size < min_size) return MakeError(ErrorCode::kParse, "{}: too short for MCAP", path);
  if (auto header = ReadHeader(); !header) return tl::unexpected(header.error());
  footer_offset = size - mcap::kMagic.size() - mcap::kRecordPrefixBytes - mcap::kFooterContentBytes;
  auto tail = ReadAt(footer_offset, size - footer_offset, 64);
  if (!tail) return tl::unexpected(tail.error());
  if (std::string_view(*tail).substr(tail->size() - mcap::kMagic.size()) != mcap::kMagic) {
    return MakeError(ErrorCode::kParse, "{}: no closing magic (an unfinished recording?)", path);
  }
  ByteReader fr(*tail);
  if (*fr.U8() != static_cast<std::uint8_t>(Op::kFooter) ||
      *fr.U64() != mcap::kFooterContentBytes) {
    return MakeError(ErrorCode::kParse, "{}: no footer before the closing magic", path);
  }
  const std::uint64_t summary_start = *fr.U64();
  const std::uint64_t offsets_start = *fr.U64();
  const std::uint32_t crc = *fr.U32();
  if (summary_start == 0) return {};
  return ReadSummary(summary_start, offsets_start, crc);
}

Expected<void> McapReader::Impl::ReadSummary(std::uint64_t start, std::uint64_t offsets_start,
                                             std::uint32_t crc) {
  if (start < mcap::kMagic.size() || start > footer_offset ||
      (offsets_start != 0 && (offsets_start < start || offsets_start > footer_offset))) {
    return MakeError(ErrorCode::kParse, "{}: summary offsets out of the file", path);
  }
  // The CRC covers the summary up to the footer's summary_offset_start field.
  const std::uint64_t crc_end = footer_offset + mcap::kRecordPrefixBytes + 16;
  auto bytes = ReadAt(start, crc_end - start, limits.max_summary_bytes);
  if (!bytes) return tl::unexpected(bytes.error());
  if (crc != 0 && mcap::Crc32(0, *bytes) != crc) {
    return MakeError(ErrorCode::kParse, "{}: summary CRC mismatch", path);
  }
  const std::uint64_t summary_end = offsets_start != 0 ? offsets_start : footer_offset;
  ByteReader r(std::string_view(*bytes).substr(0, footer_offset - start));
  while (r.remaining() > 0) {
    const std::uint64_t at = start + r.position();
    auto record = mcap::ReadRecord(r);
    if (!record) return tl::unexpected(Annotate(record.error(), path + ": summary"));
    const bool in_offsets = at >= summary_end;
    switch (record->op) {
      case Op::kSchema: {
        auto s = ParseSchema(record->content);
        if (!s) return tl::unexpected(Annotate(s.error(), path + ": schema"));
        summary.schemas[s->id] = std::move(*s);
        break;
      }
      case Op::kChannel: {
        auto c = ParseChannel(record->content);
        if (!c) return tl::unexpected(Annotate(c.error(), path + ": channel"));
        summary.channels[c->id] = std::move(*c);
        break;
      }
      case Op::kChunkIndex: {
        auto c = ParseChunkIndex(record->content);
        if (!c) return tl::unexpected(Annotate(c.error(), path + ": chunk index"));
        if (c->chunk_offset > size || c->chunk_length > size - c->chunk_offset) {
          return MakeError(ErrorCode::kParse, "{}: chunk index points past the end", path);
        }
        summary.chunk_indexes.push_back(std::move(*c));
        break;
      }
      case Op::kStatistics: {
        auto s = ParseStatistics(record->content);
        if (!s) return tl::unexpected(Annotate(s.error(), path + ": statistics"));
        summary.statistics = std::move(*s);
        break;
      }
      case Op::kSummaryOffset: {
        ByteReader o(record->content);
        auto group = o.U8();
        auto group_start = group ? o.U64() : tl::unexpected(group.error());
        auto group_length = group_start ? o.U64() : group_start;
        if (!group_length) return tl::unexpected(Annotate(group_length.error(), path));
        summary.summary_offsets[*group] = {*group_start, *group_length};
        break;
      }
      default:
        break;  // attachment and metadata indexes: not used by floornav
    }
    if (in_offsets && record->op != Op::kSummaryOffset) {
      return MakeError(ErrorCode::kParse, "{}: a non-offset record in the summary offsets", path);
    }
  }
  return {};
}

Expected<void> McapReader::Impl::Scan(
    const std::function<Expected<bool>(std::uint64_t, Op, std::string_view)>& on_record) const {
  std::uint64_t offset = mcap::kMagic.size();
  while (offset < footer_offset) {
    auto record = RecordAt(offset, footer_offset);
    if (!record) return tl::unexpected(record.error());
    const auto [op, content] = std::move(*record);
    if (op == Op::kDataEnd || op == Op::kFooter) break;
    if (op == Op::kChunk) {
      auto chunk = ParseChunk(content, limits);
      if (!chunk)
        return tl::unexpected(
            Annotate(chunk.error(), fmt::format("{}: chunk at {}", path, offset)));
      auto go = on_record(offset, op, content);
      if (!go) return tl::unexpected(go.error());
      if (!*go) return {};
      ByteReader r(chunk->records);
      while (r.remaining() > 0) {
        auto inner = mcap::ReadRecord(r);
        if (!inner)
          return tl::unexpected(
              Annotate(inner.error(), fmt::format("{}: chunk at {}", path, offset)));
        if (inner->op == Op::kChunk || inner->op == Op::kHeader || inner->op == Op::kFooter) {
          return MakeError(ErrorCode::kParse, "{}: chunk at {} holds a record it may not", path,
                           offset);
        }
        auto go_inner = on_record(offset, inner->op, inner->content);
        if (!go_inner) return tl::unexpected(go_inner.error());
        if (!*go_inner) return {};
      }
    } else {
      auto go = on_record(offset, op, content);
      if (!go) return tl::unexpected(go.error());
      if (!*go) return {};
    }
    offset += mcap::kRecordPrefixBytes + content.size();
  }
  return {};
}

McapReader::McapReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
McapReader::~McapReader() = default;

namespace {

// The file at `path`, opened for reading with its size (kNotFound when it cannot be opened).
Expected<void> OpenFile(McapReader::Impl& impl, const std::string& path) {
  impl.path = path;
  impl.file.open(path, std::ios::binary);
  if (!impl.file) return MakeError(ErrorCode::kNotFound, "{}: cannot open", path);
  impl.file.seekg(0, std::ios::end);
  impl.size = static_cast<std::uint64_t>(impl.file.tellg());
  return {};
}

void HoldBytes(McapReader::Impl& impl, std::string bytes, std::string name) {
  impl.path = std::move(name);
  impl.bytes = std::move(bytes);
  impl.in_memory = true;
  impl.size = impl.bytes.size();
}

}  // namespace

Expected<std::unique_ptr<McapReader>> McapReader::Open(const std::string& path,
                                                       McapReaderLimits limits) {
  auto impl = std::make_unique<Impl>();
  impl->limits = limits;
  if (auto ok = OpenFile(*impl, path); !ok) return tl::unexpected(ok.error());
  if (auto ok = impl->ReadStructure(/*unfinished=*/false); !ok) return tl::unexpected(ok.error());
  return std::unique_ptr<McapReader>(new McapReader(std::move(impl)));
}

Expected<std::unique_ptr<McapReader>> McapReader::FromBytes(std::string bytes, std::string name,
                                                            McapReaderLimits limits) {
  auto impl = std::make_unique<Impl>();
  impl->limits = limits;
  HoldBytes(*impl, std::move(bytes), std::move(name));
  if (auto ok = impl->ReadStructure(/*unfinished=*/false); !ok) return tl::unexpected(ok.error());
  return std::unique_ptr<McapReader>(new McapReader(std::move(impl)));
}

Expected<void> McapReader::Impl::FindDataEnd(std::uint64_t offset) {
  while (size - offset >= mcap::kRecordPrefixBytes) {
    auto prefix = ReadAt(offset, mcap::kRecordPrefixBytes, mcap::kRecordPrefixBytes);
    if (!prefix) return tl::unexpected(prefix.error());
    ByteReader r(*prefix);
    const auto op = static_cast<Op>(*r.U8());
    const std::uint64_t length = *r.U64();
    if (length > size - offset - mcap::kRecordPrefixBytes) break;  // cut short
    if (op == Op::kDataEnd || op == Op::kFooter) break;
    if (op == Op::kSchema || op == Op::kChannel) {
      auto content = ReadAt(offset + mcap::kRecordPrefixBytes, length, limits.max_record_bytes);
      if (!content) return tl::unexpected(content.error());
      if (op == Op::kSchema) {
        auto schema = ParseSchema(*content);
        if (!schema) return tl::unexpected(Annotate(schema.error(), path + ": schema"));
        summary.schemas[schema->id] = std::move(*schema);
      } else {
        auto channel = ParseChannel(*content);
        if (!channel) return tl::unexpected(Annotate(channel.error(), path + ": channel"));
        summary.channels[channel->id] = std::move(*channel);
      }
    }
    offset += mcap::kRecordPrefixBytes + length;
  }
  footer_offset = offset;
  return {};
}

Expected<std::unique_ptr<McapReader>> McapReader::OpenUnfinished(const std::string& path,
                                                                 McapReaderLimits limits) {
  auto impl = std::make_unique<Impl>();
  impl->limits = limits;
  if (auto ok = OpenFile(*impl, path); !ok) return tl::unexpected(ok.error());
  if (auto ok = impl->ReadStructure(/*unfinished=*/true); !ok) return tl::unexpected(ok.error());
  return std::unique_ptr<McapReader>(new McapReader(std::move(impl)));
}

Expected<std::unique_ptr<McapReader>> McapReader::FromBytesUnfinished(std::string bytes,
                                                                      std::string name,
                                                                      McapReaderLimits limits) {
  auto impl = std::make_unique<Impl>();
  impl->limits = limits;
  HoldBytes(*impl, std::move(bytes), std::move(name));
  if (auto ok = impl->ReadStructure(/*unfinished=*/true); !ok) return tl::unexpected(ok.error());
  return std::unique_ptr<McapReader>(new McapReader(std::move(impl)));
}

const McapSummary& McapReader::summary() const { return impl_->summary; }
std::uint64_t McapReader::file_size() const { return impl_->size; }

Expected<void> McapReader::ForEachMessage(
    const std::function<bool(const McapMessage&)>& on_message) const {
  std::set<std::uint16_t> channels;
  for (const auto& [id, c] : impl_->summary.channels) channels.insert(id);
  return impl_->Scan([&](std::uint64_t, Op op, std::string_view content) -> Expected<bool> {
    if (op == Op::kChannel) {
      auto c = ParseChannel(content);
      if (!c) return tl::unexpected(c.error());
      channels.insert(c->id);
    } else if (op == Op::kMessage) {
      auto m = ParseMessage(content);
      if (!m) return tl::unexpected(m.error());
      if (!channels.contains(m->channel_id)) {
        return MakeError(ErrorCode::kParse, "{}: message on undeclared channel {}", impl_->path,
                         m->channel_id);
      }
      return on_message(*m);
    }
    return true;
  });
}

Expected<void> McapReader::Verify() const {
  const Impl& m = *impl_;
  // The data section CRC: everything before the DataEnd record.
  std::uint64_t data_end = 0;
  std::uint32_t stored_crc = 0;
  std::uint64_t messages = 0;
  std::map<std::uint16_t, std::uint64_t> per_channel;
  struct SeenMessage {
    std::uint64_t at = 0;  // in the chunk's records
    std::uint16_t channel = 0;
    std::uint64_t log_time_ns = 0;
  };
  struct SeenChunk {
    std::uint64_t offset, length, uncompressed, compressed, start_ns, end_ns;
    // Only the last chunk keeps its messages (message indexes follow their chunk): a file of
    // many chunks of tiny messages costs the memory of one chunk's list, not of all of them.
    std::vector<SeenMessage> messages;  // in record order, so sorted by `at`
    std::map<std::uint16_t, std::uint64_t> per_channel;
  };
  std::vector<SeenChunk> chunks;
  std::map<std::uint16_t, std::uint64_t> index_offsets;  // of the chunk being indexed
  std::uint64_t offset = mcap::kMagic.size();
  std::uint32_t crc = mcap::Crc32(0, mcap::kMagic);
  while (offset < m.footer_offset) {
    auto record = m.RecordAt(offset, m.footer_offset);
    if (!record) return tl::unexpected(record.error());
    const auto& [op, content] = *record;
    const std::uint64_t length = mcap::kRecordPrefixBytes + content.size();
    if (op == Op::kDataEnd) {
      ByteReader r(content);
      auto v = r.U32();
      if (!v) return tl::unexpected(v.error());
      stored_crc = *v;
      data_end = offset;
      break;
    }
    {
      auto prefix = m.ReadAt(offset, mcap::kRecordPrefixBytes, mcap::kRecordPrefixBytes);
      if (!prefix) return tl::unexpected(prefix.error());
      crc = mcap::Crc32(mcap::Crc32(crc, *prefix), content);
    }
    if (op == Op::kChunk) {
      auto chunk = ParseChunk(content, m.limits);
      if (!chunk)
        return tl::unexpected(
            Annotate(chunk.error(), fmt::format("{}: chunk at {}", m.path, offset)));
      SeenChunk seen{offset,
                     length,
                     chunk->records.size(),
                     chunk->compressed_size,
                     chunk->start_ns,
                     chunk->end_ns,
                     {},
                     {}};
      ByteReader r(chunk->records);
      while (r.remaining() > 0) {
        const std::uint64_t at = r.position();
        auto inner = mcap::ReadRecord(r);
        if (!inner) return tl::unexpected(inner.error());
        if (inner->op != Op::kMessage) continue;
        auto msg = ParseMessage(inner->content);
        if (!msg) return tl::unexpected(msg.error());
        if (msg->log_time_ns < seen.start_ns || msg->log_time_ns > seen.end_ns) {
          return MakeError(ErrorCode::kParse, "{}: chunk at {}: a message outside its time range",
                           m.path, offset);
        }
        seen.messages.push_back({at, msg->channel_id, msg->log_time_ns});
        ++seen.per_channel[msg->channel_id];
        ++messages;
        ++per_channel[msg->channel_id];
      }
      if (!chunks.empty()) std::vector<SeenMessage>().swap(chunks.back().messages);
      chunks.push_back(std::move(seen));
    } else if (op == Op::kMessageIndex) {
      if (chunks.empty()) {
        return MakeError(ErrorCode::kParse, "{}: message index before any chunk", m.path);
      }
      ByteReader r(content);
      auto channel = r.U16();
      auto bytes = channel ? r.U32() : tl::unexpected(channel.error());
      if (!bytes) return tl::unexpected(bytes.error());
      if (*bytes % 16 != 0 || *bytes != r.remaining()) {
        return MakeError(ErrorCode::kParse, "{}: message index at {} is malformed", m.path, offset);
      }
      const auto& seen = chunks.back();
      std::uint64_t entries = 0;
      const auto counted = seen.per_channel.find(*channel);
      const std::uint64_t expected = counted == seen.per_channel.end() ? 0 : counted->second;
      while (r.remaining() > 0) {
        const std::uint64_t t = *r.U64();
        const std::uint64_t at = *r.U64();
        const auto it =
            std::lower_bound(seen.messages.begin(), seen.messages.end(), at,
                             [](const SeenMessage& a, std::uint64_t b) { return a.at < b; });
        if (it == seen.messages.end() || it->at != at || it->channel != *channel ||
            it->log_time_ns != t) {
          return MakeError(ErrorCode::kParse,
                           "{}: message index at {} points at no message of its channel", m.path,
                           offset);
        }
        ++entries;
      }
      if (entries != expected) {
        return MakeError(ErrorCode::kParse, "{}: message index at {} lists {} of {} messages",
                         m.path, offset, entries, expected);
      }
      index_offsets[*channel] = offset;
    }
    offset += length;
  }
  if (data_end == 0) return MakeError(ErrorCode::kParse, "{}: no data end record", m.path);
  if (stored_crc != 0 && stored_crc != crc) {
    return MakeError(ErrorCode::kParse, "{}: data section CRC mismatch", m.path);
  }
  const McapSummary& s = m.summary;
  if (s.chunk_indexes.size() != chunks.size()) {
    return MakeError(ErrorCode::kParse, "{}: {} chunk indexes for {} chunks", m.path,
                     s.chunk_indexes.size(), chunks.size());
  }
  for (std::size_t i = 0; i < chunks.size(); ++i) {
    const auto& c = chunks[i];
    const auto& x = s.chunk_indexes[i];
    if (x.chunk_offset != c.offset || x.chunk_length != c.length ||
        x.uncompressed_size != c.uncompressed || x.compressed_size != c.compressed ||
        x.message_start_ns != c.start_ns || x.message_end_ns != c.end_ns) {
      return MakeError(ErrorCode::kParse, "{}: chunk index {} disagrees with its chunk", m.path, i);
    }
    for (const auto& [channel, at] : x.message_index_offsets) {
      if (at < c.offset + c.length || at >= c.offset + c.length + x.message_index_length) {
        return MakeError(ErrorCode::kParse,
                         "{}: chunk index {}: message index of channel {} "
                         "outside the chunk's indexes",
                         m.path, i, channel);
      }
    }
  }
  if (s.statistics) {
    if (s.statistics->message_count != messages || s.statistics->chunk_count != chunks.size() ||
        s.statistics->channel_message_counts != per_channel) {
      return MakeError(ErrorCode::kParse, "{}: statistics disagree with the data ({} messages)",
                       m.path, messages);
    }
  }
  return {};
}

}  // namespace floornav::foxglove
