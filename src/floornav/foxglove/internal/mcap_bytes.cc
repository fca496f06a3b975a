#include "floornav/foxglove/internal/mcap_bytes.h"

#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include <memory>

namespace floornav::foxglove::mcap {

std::uint32_t Crc32(std::uint32_t crc, std::string_view data) {
  // zlib's crc32 takes a uInt length: feed large ranges in pieces.
  const auto* p = reinterpret_cast<const Bytef*>(data.data());
  std::size_t left = data.size();
  uLong c = crc;
  while (left > 0) {
    const uInt n = static_cast<uInt>(std::min<std::size_t>(left, 1u << 30));
    c = crc32(c, p, n);
    p += n;
    left -= n;
  }
  return static_cast<std::uint32_t>(c);
}

void ByteWriter::StringMap(const std::map<std::string, std::string>& m) {
  std::uint32_t bytes = 0;
  for (const auto& [k, v] : m) bytes += static_cast<std::uint32_t>(8 + k.size() + v.size());
  U32(bytes);
  for (const auto& [k, v] : m) {
    String(k);
    String(v);
  }
}

std::size_t ByteWriter::BeginRecord(Op op) {
  const std::size_t begin = out_.size();
  U8(static_cast<std::uint8_t>(op));
  U64(0);
  return begin;
}

void ByteWriter::EndRecord(std::size_t begin) {
  const std::uint64_t length = out_.size() - begin - kRecordPrefixBytes;
  for (int i = 0; i < 8; ++i) {
    out_[begin + 1 + i] = static_cast<char>((length >> (8 * i)) & 0xFF);
  }
}

Expected<std::uint64_t> ByteReader::Le(int bytes) {
  if (remaining() < static_cast<std::size_t>(bytes)) {
    return MakeError(ErrorCode::kParse, "field of {} bytes runs past the end of its record", bytes);
  }
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) {
    v |= static_cast<std::uint64_t>(static_cast<unsigned char>(data_[pos_ + i])) << (8 * i);
  }
  pos_ += bytes;
  return v;
}

Expected<std::uint8_t> ByteReader::U8() {
  auto v = Le(1);
  if (!v) return tl::unexpected(v.error());
  return static_cast<std::uint8_t>(*v);
}
Expected<std::uint16_t> ByteReader::U16() {
  auto v = Le(2);
  if (!v) return tl::unexpected(v.error());
  return static_cast<std::uint16_t>(*v);
}
Expected<std::uint32_t> ByteReader::U32() {
  auto v = Le(4);
  if (!v) return tl::unexpected(v.error());
  return static_cast<std::uint32_t>(*v);
}
Expected<std::uint64_t> ByteReader::U64() { return Le(8); }

Expected<std::string_view> ByteReader::Bytes(std::uint64_t count) {
  if (count > remaining()) {
    return MakeError(ErrorCode::kParse, "{} bytes announced, only {} left in the record", count,
                     remaining());
  }
  const std::string_view out = data_.substr(pos_, count);
  pos_ += count;
  return out;
}

Expected<std::string_view> ByteReader::String() {
  auto n = U32();
  if (!n) return tl::unexpected(n.error());
  return Bytes(*n);
}

Expected<std::map<std::string, std::string>> ByteReader::StringMap() {
  auto bytes = U32();
  if (!bytes) return tl::unexpected(bytes.error());
  auto body = Bytes(*bytes);
  if (!body) return tl::unexpected(body.error());
  ByteReader r(*body);
  std::map<std::string, std::string> out;
  while (r.remaining() > 0) {
    auto k = r.String();
    if (!k) return tl::unexpected(k.error());
    auto v = r.String();
    if (!v) return tl::unexpected(v.error());
    out.emplace(std::string(*k), std::string(*v));
  }
  return out;
}

Expected<RecordView> ReadRecord(ByteReader& reader) {
  auto op = reader.U8();
  if (!op) return tl::unexpected(op.error());
  auto length = reader.U64();
  if (!length) return tl::unexpected(length.error());
  auto content = reader.Bytes(*length);
  if (!content) return tl::unexpected(content.error());
  return RecordView{static_cast<Op>(*op), *content};
}

namespace {

Expected<std::string> CompressLz4(std::string_view data, int level) {
  LZ4F_preferences_t prefs{};
  prefs.compressionLevel = level;
  prefs.frameInfo.contentSize = data.size();
  std::string out(LZ4F_compressFrameBound(data.size(), &prefs), '\0');
  const std::size_t n =
      LZ4F_compressFrame(out.data(), out.size(), data.data(), data.size(), &prefs);
  if (LZ4F_isError(n)) {
    return MakeError(ErrorCode::kInternal, "lz4: {}", LZ4F_getErrorName(n));
  }
  out.resize(n);
  return out;
}

Expected<std::string> DecompressLz4(std::string_view data, std::uint64_t size) {
  LZ4F_dctx* raw = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION))) {
    return MakeError(ErrorCode::kInternal, "lz4: cannot create a decompression context");
  }
  std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> ctx(
      raw, &LZ4F_freeDecompressionContext);
  // The frame header first: a chunk that is no LZ4 frame, or whose frame states a size other
  // than the one announced, is refused before the output is allocated. (No bytes at all still
  // decompress to nothing, as they always did.)
  std::size_t in_pos = 0;
  if (!data.empty()) {
    LZ4F_frameInfo_t info{};
    in_pos = data.size();
    const std::size_t header = LZ4F_getFrameInfo(ctx.get(), &info, data.data(), &in_pos);
    if (LZ4F_isError(header)) {
      return MakeError(ErrorCode::kParse, "lz4 chunk: {}", LZ4F_getErrorName(header));
    }
    if (info.contentSize != 0 && info.contentSize != size) {
      return MakeError(ErrorCode::kParse, "lz4 chunk: its frame holds {} bytes, {} announced",
                       info.contentSize, size);
    }
  }
  std::string out(size, '\0');
  std::size_t out_pos = 0;
  while (in_pos < data.size()) {
    std::size_t in_n = data.size() - in_pos;
    std::size_t out_n = out.size() - out_pos;
    const std::size_t hint = LZ4F_decompress(ctx.get(), out.data() + out_pos, &out_n,
                                             data.data() + in_pos, &in_n, nullptr);
    if (LZ4F_isError(hint)) {
      return MakeError(ErrorCode::kParse, "lz4 chunk: {}", LZ4F_getErrorName(hint));
    }
    in_pos += in_n;
    out_pos += out_n;
    if (hint == 0) break;           // frame complete
    if (in_n == 0 && out_n == 0) {  // no progress: output full or input exhausted
      return MakeError(ErrorCode::kParse, "lz4 chunk: larger than its announced {} bytes", size);
    }
  }
  if (out_pos != size || in_pos != data.size()) {
    return MakeError(ErrorCode::kParse, "lz4 chunk: {} bytes decompressed, {} announced", out_pos,
                     size);
  }
  return out;
}

}  // namespace

Expected<std::string> Compress(std::string_view compression, std::string_view data, int level) {
  if (compression.empty()) return std::string(data);
  if (compression == "zstd") {
    std::string out(ZSTD_compressBound(data.size()), '\0');
    const std::size_t n = ZSTD_compress(out.data(), out.size(), data.data(), data.size(), level);
    if (ZSTD_isError(n)) return MakeError(ErrorCode::kInternal, "zstd: {}", ZSTD_getErrorName(n));
    out.resize(n);
    return out;
  }
  if (compression == "lz4") return CompressLz4(data, level);
  return MakeError(ErrorCode::kUnsupported, "MCAP compression '{}' (zstd, lz4 or none)",
                   compression);
}

Expected<std::string> Decompress(std::string_view compression, std::string_view data,
                                 std::uint64_t uncompressed_size) {
  if (compression.empty()) {
    if (data.size() != uncompressed_size) {
      return MakeError(ErrorCode::kParse, "uncompressed chunk of {} bytes announces {}",
                       data.size(), uncompressed_size);
    }
    return std::string(data);
  }
  if (compression == "zstd") {
    // The frames' headers first: bytes that are no sequence of zstd frames, or frames whose
    // stated sizes add up to another size than announced, are refused before the output is
    // allocated. A frame that does not state its size leaves the check to the decompression.
    std::uint64_t stated = 0;
    bool all_stated = true;
    for (std::string_view rest = data; !rest.empty();) {
      const unsigned long long n = ZSTD_getFrameContentSize(rest.data(), rest.size());
      if (n == ZSTD_CONTENTSIZE_ERROR) {
        return MakeError(ErrorCode::kParse, "zstd chunk: not a zstd frame");
      }
      const std::size_t frame_bytes = ZSTD_findFrameCompressedSize(rest.data(), rest.size());
      if (ZSTD_isError(frame_bytes) || frame_bytes == 0) {
        return MakeError(ErrorCode::kParse, "zstd chunk: a frame cut short");
      }
      if (n == ZSTD_CONTENTSIZE_UNKNOWN) {
        all_stated = false;
      } else if (n > uncompressed_size - stated) {
        return MakeError(ErrorCode::kParse, "zstd chunk: its frames hold more than {} bytes",
                         uncompressed_size);
      } else {
        stated += n;
      }
      rest.remove_prefix(frame_bytes);
    }
    if (all_stated && stated != uncompressed_size) {
      return MakeError(ErrorCode::kParse, "zstd chunk: its frames hold {} bytes, {} announced",
                       stated, uncompressed_size);
    }
    std::string out(uncompressed_size, '\0');
    const std::size_t n = ZSTD_decompress(out.data(), out.size(), data.data(), data.size());
    if (ZSTD_isError(n)) {
      return MakeError(ErrorCode::kParse, "zstd chunk: {}", ZSTD_getErrorName(n));
    }
    if (n != uncompressed_size) {
      return MakeError(ErrorCode::kParse, "zstd chunk: {} bytes decompressed, {} announced", n,
                       uncompressed_size);
    }
    return out;
  }
  if (compression == "lz4") return DecompressLz4(data, uncompressed_size);
  return MakeError(ErrorCode::kUnsupported, "MCAP chunk compression '{}'", compression);
}

}  // namespace floornav::foxglove::mcap
