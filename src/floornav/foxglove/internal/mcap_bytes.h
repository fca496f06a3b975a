// The MCAP file format's building blocks (mcap.dev/spec): opcodes, little-endian field
// encoding, bounded field decoding, CRC-32 and chunk compression. Shared by the writer and the
// reader; not part of the module's interface.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>

#include "floornav/core/error.h"

namespace floornav::foxglove::mcap {

// "\x89MCAP0\r\n": the major version 0 of the format.
inline constexpr std::string_view kMagic{"\x89MCAP0\r\n", 8};

enum class Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// A record: opcode (1 byte) + content length (8 bytes) + content.
inline constexpr std::size_t kRecordPrefixBytes = 9;
// The footer's content: summary_start, summary_offset_start, summary_crc.
inline constexpr std::size_t kFooterContentBytes = 8 + 8 + 4;

// CRC-32 (ISO-HDLC, the zlib one) of `data`, continuing from `crc` (0 to start).
std::uint32_t Crc32(std::uint32_t crc, std::string_view data);

// Appends little-endian fields to a byte string.
class ByteWriter {
 public:
  explicit ByteWriter(std::string& out) : out_(out) {}
  void U8(std::uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void U16(std::uint16_t v) { Le(v, 2); }
  void U32(std::uint32_t v) { Le(v, 4); }
  void U64(std::uint64_t v) { Le(v, 8); }
  void String(std::string_view s) {  // u32 length + bytes
    U32(static_cast<std::uint32_t>(s.size()));
    out_.append(s);
  }
  void Bytes32(std::string_view s) { String(s); }  // u32 length + bytes
  void Raw(std::string_view s) { out_.append(s); }
  void StringMap(const std::map<std::string, std::string>& m);  // u32 byte length + pairs
  // Starts a record: writes the opcode and a length placeholder; EndRecord fills it in.
  std::size_t BeginRecord(Op op);
  void EndRecord(std::size_t begin);
  std::size_t size() const { return out_.size(); }

 private:
  void Le(std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
  }
  std::string& out_;
};

// Reads little-endian fields from a byte range; every read is bounded by the range, and a
// failed read leaves an error (kParse) instead of reading past the end.
class ByteReader {
 public:
  explicit ByteReader(std::string_view data) : data_(data) {}
  Expected<std::uint8_t> U8();
  Expected<std::uint16_t> U16();
  Expected<std::uint32_t> U32();
  Expected<std::uint64_t> U64();
  Expected<std::string_view> String();                    // u32 length + bytes
  Expected<std::string_view> Bytes(std::uint64_t count);  // exactly count bytes
  Expected<std::map<std::string, std::string>> StringMap();
  std::string_view Rest() const { return data_.substr(pos_); }
  std::size_t remaining() const { return data_.size() - pos_; }
  std::size_t position() const { return pos_; }

 private:
  Expected<std::uint64_t> Le(int bytes);
  std::string_view data_;
  std::size_t pos_ = 0;
};

// A record read from a byte range: its opcode and its content.
struct RecordView {
  Op op = Op::kHeader;
  std::string_view content;
};
// Reads the record at the reader's position; kParse when its length runs past the range.
Expected<RecordView> ReadRecord(ByteReader& reader);

// Chunk compression: "" (none), "zstd", "lz4" (the LZ4 frame format).
Expected<std::string> Compress(std::string_view compression, std::string_view data, int level);
// Decompresses into exactly `uncompressed_size` bytes (the chunk says how many); anything else
// is kParse. The caller bounds uncompressed_size before calling.
Expected<std::string> Decompress(std::string_view compression, std::string_view data,
                                 std::uint64_t uncompressed_size);

}  // namespace floornav::foxglove::mcap
