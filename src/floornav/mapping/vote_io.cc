#include "floornav/mapping/vote_io.h"

#include <array>
#include <cmath>
#include <cstring>

#include "floornav/core/checked.h"
#include "floornav/core/file_util.h"
#include "floornav/core/limits.h"

namespace floornav::mapping {

namespace {

constexpr char kMagic[8] = {'F', 'N', 'V', 'O', 'T', 'E', 'S', '1'};

}  // namespace

std::uint32_t VoteFileCrc32(const char* data, std::size_t n) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t crc = 0xffffffffu;
  for (std::size_t i = 0; i < n; ++i) {
    crc = table[(crc ^ static_cast<std::uint8_t>(data[i])) & 0xffu] ^ (crc >> 8);
  }
  return crc ^ 0xffffffffu;
}

namespace {

// Little-endian on every platform floornav targets (x86-64, aarch64); values are memcpy'd.
template <class T>
void Put(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T));
}

class Reader {
 public:
  Reader(const std::string& bytes, std::size_t end) : bytes_(bytes), end_(end) {}
  template <class T>
  bool Get(T& value) {
    if (pos_ + sizeof(T) > end_) return false;
    std::memcpy(&value, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  const char* Take(std::size_t n) {
    if (pos_ + n > end_) return nullptr;
    const char* p = bytes_.data() + pos_;
    pos_ += n;
    return p;
  }
  std::size_t remaining() const { return end_ - pos_; }

 private:
  const std::string& bytes_;
  std::size_t end_;
  std::size_t pos_ = sizeof(kMagic);
};

}  // namespace

std::string EncodeVotes(const VoteGrid& grid) {
  const auto& o = grid.options();
  const auto tiles = grid.AllocatedTiles();
  const std::size_t T2 = static_cast<std::size_t>(grid.tile_size()) * grid.tile_size();
  std::string out;
  out.reserve(64 + tiles.size() * (8 + T2) + 4);
  out.append(kMagic, sizeof(kMagic));
  Put(out, o.resolution_m);
  Put(out, grid.anchor().x);
  Put(out, grid.anchor().y);
  for (int v : {o.tile_size_cells, o.vote_free, o.vote_occupied, o.min_vote, o.max_vote,
                o.free_threshold, o.occupied_threshold}) {
    Put(out, static_cast<std::int32_t>(v));
  }
  Put(out, static_cast<std::uint64_t>(tiles.size()));
  for (const CellIndex t : tiles) {
    Put(out, static_cast<std::int32_t>(t.x));
    Put(out, static_cast<std::int32_t>(t.y));
    out.append(reinterpret_cast<const char*>(grid.TileData(t.x, t.y)), T2);
  }
  Put(out, VoteFileCrc32(out.data(), out.size()));
  return out;
}

Expected<VoteGrid> DecodeVotes(const std::string& bytes, const std::string& source) {
  if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    return MakeError(ErrorCode::kParse, "{}: not a floornav vote file (bad magic number)", source);
  }
  if (bytes.size() < sizeof(kMagic) + 4) {
    return MakeError(ErrorCode::kParse, "{}: truncated vote file", source);
  }
  const std::size_t body = bytes.size() - 4;
  std::uint32_t stored_crc;
  std::memcpy(&stored_crc, bytes.data() + body, 4);
  if (VoteFileCrc32(bytes.data(), body) != stored_crc) {
    return MakeError(ErrorCode::kParse, "{}: vote file is corrupt or truncated (CRC mismatch)",
                     source);
  }
  Reader in(bytes, body);
  VoteGridOptions o;
  Point2 anchor;
  std::int32_t ints[7];
  std::uint64_t tile_count = 0;
  bool ok = in.Get(o.resolution_m) && in.Get(anchor.x) && in.Get(anchor.y);
  for (auto& v : ints) ok = ok && in.Get(v);
  ok = ok && in.Get(tile_count);
  if (!ok) return MakeError(ErrorCode::kParse, "{}: truncated vote file header", source);
  o.tile_size_cells = ints[0];
  o.vote_free = ints[1];
  o.vote_occupied = ints[2];
  o.min_vote = ints[3];
  o.max_vote = ints[4];
  o.free_threshold = ints[5];
  o.occupied_threshold = ints[6];
  if (auto valid = Validate(o); !valid) {
    return MakeError(ErrorCode::kParse, "{}: bad grid options: {}", source, valid.error().message);
  }
  if (!(o.resolution_m >= limits::kMinResolutionM && o.resolution_m <= limits::kMaxResolutionM)) {
    return MakeError(ErrorCode::kParse, "{}: resolution {} m is outside the limit of {}..{} m",
                     source, o.resolution_m, limits::kMinResolutionM, limits::kMaxResolutionM);
  }
  for (const double v : {anchor.x, anchor.y}) {
    if (auto ok = CheckedMagnitude(v, "anchor", limits::kMaxCoordinateM); !ok) {
      return MakeError(ErrorCode::kParse, "{}: {} m", source, ok.error().message);
    }
  }
  const std::size_t T2 = static_cast<std::size_t>(o.tile_size_cells) * o.tile_size_cells;
  if (tile_count > in.remaining() / (8 + T2) || tile_count * (8 + T2) != in.remaining()) {
    return MakeError(ErrorCode::kParse,
                     "{}: {} tiles declared but the file holds {} bytes of tiles", source,
                     tile_count, in.remaining());
  }
  VoteGrid grid(o, anchor);
  for (std::uint64_t k = 0; k < tile_count; ++k) {
    std::int32_t tx, ty;
    in.Get(tx);
    in.Get(ty);
    const char* data = in.Take(T2);
    if (tx < -VoteGrid::kMaxTileIndex || tx >= VoteGrid::kMaxTileIndex ||
        ty < -VoteGrid::kMaxTileIndex || ty >= VoteGrid::kMaxTileIndex) {
      return MakeError(ErrorCode::kParse, "{}: tile ({}, {}) is out of range", source, tx, ty);
    }
    if (grid.TileData(tx, ty)) {
      return MakeError(ErrorCode::kParse, "{}: tile ({}, {}) appears twice", source, tx, ty);
    }
    std::int8_t* dst = grid.MutableTileData(tx, ty);
    for (std::size_t i = 0; i < T2; ++i) {
      const int v = static_cast<std::int8_t>(data[i]);
      if (v < o.min_vote || v > o.max_vote) {
        return MakeError(ErrorCode::kParse, "{}: vote {} outside [{}, {}]", source, v, o.min_vote,
                         o.max_vote);
      }
      dst[i] = static_cast<std::int8_t>(v);
    }
  }
  return grid;
}

Expected<void> SaveVotes(const VoteGrid& grid, const std::string& path) {
  return WriteFileAtomic(path, EncodeVotes(grid));
}

Expected<VoteGrid> LoadVotes(const std::string& path) {
  auto bytes = ReadFile(path);
  if (!bytes) return tl::unexpected(bytes.error());
  return DecodeVotes(*bytes, path);
}

}  // namespace floornav::mapping
