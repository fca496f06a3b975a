#include "floornav/mapping/vote_grid.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "floornav/core/check.h"

namespace floornav::mapping {

Expected<void> Validate(const VoteGridOptions& o) {
  if (!(o.resolution_m > 0) || !std::isfinite(o.resolution_m)) {
    return MakeError(ErrorCode::kInvalidArgument, "resolution_m must be a positive number, got {}",
                     o.resolution_m);
  }
  if (o.tile_size_cells < 8 || o.tile_size_cells > 256 ||
      !std::has_single_bit(static_cast<unsigned>(o.tile_size_cells))) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "tile_size_cells must be a power of two in [8, 256], got {}",
                     o.tile_size_cells);
  }
  if (o.vote_free < 1 || o.vote_occupied < 1) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "vote_free and vote_occupied must be at least 1, got {} and {}", o.vote_free,
                     o.vote_occupied);
  }
  if (o.min_vote < -127 || o.max_vote > 127) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "min_vote and max_vote must lie in [-127, 127], got {} and {}", o.min_vote,
                     o.max_vote);
  }
  if (!(o.min_vote <= o.occupied_threshold && o.occupied_threshold < 0 && 0 < o.free_threshold &&
        o.free_threshold <= o.max_vote)) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "need min_vote <= occupied_threshold < 0 < free_threshold <= max_vote, got "
                     "{} <= {} < 0 < {} <= {}",
                     o.min_vote, o.occupied_threshold, o.free_threshold, o.max_vote);
  }
  return {};
}

VoteGrid::VoteGrid(const VoteGridOptions& options, Point2 anchor)
    : options_(options), anchor_(anchor) {
  FLOORNAV_CHECK_MSG(Validate(options).has_value(), "invalid VoteGridOptions");
  FLOORNAV_CHECK(IsFinite(anchor));
  tile_shift_ = std::countr_zero(static_cast<unsigned>(options.tile_size_cells));
  tile_mask_ = options.tile_size_cells - 1;
}

VoteGrid::VoteGrid(const VoteGrid& other)
    : options_(other.options_),
      anchor_(other.anchor_),
      tile_shift_(other.tile_shift_),
      tile_mask_(other.tile_mask_),
      dir_x0_(other.dir_x0_),
      dir_y0_(other.dir_y0_),
      dir_w_(other.dir_w_),
      dir_h_(other.dir_h_),
      tile_count_(other.tile_count_) {
  const std::size_t cells = static_cast<std::size_t>(tile_size()) * tile_size();
  tiles_.resize(other.tiles_.size());
  for (std::size_t i = 0; i < tiles_.size(); ++i) {
    if (!other.tiles_[i]) continue;
    tiles_[i] = std::make_unique<std::int8_t[]>(cells);
    std::memcpy(tiles_[i].get(), other.tiles_[i].get(), cells);
  }
}

VoteGrid& VoteGrid::operator=(const VoteGrid& other) {
  if (this != &other) *this = VoteGrid(other);
  return *this;
}

CellIndex VoteGrid::CellAt(Point2 p_map) const {
  return {static_cast<int>(std::floor((p_map.x - anchor_.x) / options_.resolution_m)),
          static_cast<int>(std::floor((p_map.y - anchor_.y) / options_.resolution_m))};
}

Point2 VoteGrid::CellCenter(CellIndex c) const {
  return {anchor_.x + (c.x + 0.5) * options_.resolution_m,
          anchor_.y + (c.y + 0.5) * options_.resolution_m};
}

std::int8_t* VoteGrid::FindTile(int tx, int ty) const {
  const int ix = tx - dir_x0_;
  const int iy = ty - dir_y0_;
  if (ix < 0 || iy < 0 || ix >= dir_w_ || iy >= dir_h_) return nullptr;
  return tiles_[static_cast<std::size_t>(iy) * dir_w_ + ix].get();
}

void VoteGrid::GrowDirectory(int tx, int ty) {
  if (dir_w_ == 0) {
    // First tile: a small directory around it.
    dir_x0_ = std::max(tx - 2, -kMaxTileIndex);
    dir_y0_ = std::max(ty - 2, -kMaxTileIndex);
    dir_w_ = std::min(tx + 3, kMaxTileIndex) - dir_x0_;
    dir_h_ = std::min(ty + 3, kMaxTileIndex) - dir_y0_;
    tiles_.clear();
    tiles_.resize(static_cast<std::size_t>(dir_w_) * dir_h_);
    return;
  }
  int x0 = dir_x0_, y0 = dir_y0_, x1 = dir_x0_ + dir_w_, y1 = dir_y0_ + dir_h_;
  // Grow by at least half the current size on the side that needs it, so growth is amortised.
  if (tx < x0) x0 = std::min(tx, x0 - std::max(2, dir_w_ / 2));
  if (tx >= x1) x1 = std::max(tx + 1, x1 + std::max(2, dir_w_ / 2));
  if (ty < y0) y0 = std::min(ty, y0 - std::max(2, dir_h_ / 2));
  if (ty >= y1) y1 = std::max(ty + 1, y1 + std::max(2, dir_h_ / 2));
  x0 = std::max(x0, -kMaxTileIndex);
  y0 = std::max(y0, -kMaxTileIndex);
  x1 = std::min(x1, kMaxTileIndex);
  y1 = std::min(y1, kMaxTileIndex);
  const int w = x1 - x0, h = y1 - y0;
  std::vector<std::unique_ptr<std::int8_t[]>> grown(static_cast<std::size_t>(w) * h);
  for (int iy = 0; iy < dir_h_; ++iy) {
    for (int ix = 0; ix < dir_w_; ++ix) {
      grown[static_cast<std::size_t>(iy + dir_y0_ - y0) * w + (ix + dir_x0_ - x0)] =
          std::move(tiles_[static_cast<std::size_t>(iy) * dir_w_ + ix]);
    }
  }
  tiles_ = std::move(grown);
  dir_x0_ = x0;
  dir_y0_ = y0;
  dir_w_ = w;
  dir_h_ = h;
}

std::int8_t* VoteGrid::MutableTileData(int tx, int ty) {
  FLOORNAV_CHECK(tx >= -kMaxTileIndex && tx < kMaxTileIndex && ty >= -kMaxTileIndex &&
                 ty < kMaxTileIndex);
  int ix = tx - dir_x0_;
  int iy = ty - dir_y0_;
  if (ix < 0 || iy < 0 || ix >= dir_w_ || iy >= dir_h_) {
    GrowDirectory(tx, ty);
    ix = tx - dir_x0_;
    iy = ty - dir_y0_;
  }
  auto& tile = tiles_[static_cast<std::size_t>(iy) * dir_w_ + ix];
  if (!tile) {
    const std::size_t cells = static_cast<std::size_t>(tile_size()) * tile_size();
    tile = std::make_unique<std::int8_t[]>(cells);  // value-initialised: zero votes
    ++tile_count_;
  }
  return tile.get();
}

const std::int8_t* VoteGrid::TileData(int tx, int ty) const { return FindTile(tx, ty); }

void VoteGrid::AddVote(CellIndex c, int delta) {
  if (!InRange(c)) return;
  std::int8_t* tile = MutableTileData(c.x >> tile_shift_, c.y >> tile_shift_);
  std::int8_t& v = tile[((c.y & tile_mask_) << tile_shift_) | (c.x & tile_mask_)];
  v = static_cast<std::int8_t>(std::clamp(v + delta, options_.min_vote, options_.max_vote));
}

void VoteGrid::AddVote(Point2 p_map, int delta) {
  if (!IsFinite(p_map)) return;
  AddVote(CellAt(p_map), delta);
}

void VoteGrid::SetVote(CellIndex c, int vote) {
  if (!InRange(c)) return;
  std::int8_t* tile = MutableTileData(c.x >> tile_shift_, c.y >> tile_shift_);
  tile[((c.y & tile_mask_) << tile_shift_) | (c.x & tile_mask_)] =
      static_cast<std::int8_t>(std::clamp(vote, options_.min_vote, options_.max_vote));
}

int VoteGrid::VoteAt(CellIndex c) const {
  const std::int8_t* tile = FindTile(c.x >> tile_shift_, c.y >> tile_shift_);
  if (!tile) return 0;
  return tile[((c.y & tile_mask_) << tile_shift_) | (c.x & tile_mask_)];
}

CellState VoteGrid::StateAt(Point2 p_map) const {
  if (!IsFinite(p_map)) return CellState::kUnknown;
  const double fx = (p_map.x - anchor_.x) / options_.resolution_m;
  const double fy = (p_map.y - anchor_.y) / options_.resolution_m;
  if (std::abs(fx) > 1e9 || std::abs(fy) > 1e9) return CellState::kUnknown;  // beyond any tile
  return StateAt(CellIndex{static_cast<int>(std::floor(fx)), static_cast<int>(std::floor(fy))});
}

bool VoteGrid::IsAllocated(CellIndex c) const {
  return FindTile(c.x >> tile_shift_, c.y >> tile_shift_) != nullptr;
}

std::vector<CellIndex> VoteGrid::AllocatedTiles() const {
  std::vector<CellIndex> out;
  out.reserve(tile_count_);
  for (int iy = 0; iy < dir_h_; ++iy) {
    for (int ix = 0; ix < dir_w_; ++ix) {
      if (tiles_[static_cast<std::size_t>(iy) * dir_w_ + ix]) {
        out.push_back({ix + dir_x0_, iy + dir_y0_});
      }
    }
  }
  return out;
}

CellBounds VoteGrid::AllocatedBounds() const {
  CellBounds b;
  bool any = false;
  for (const CellIndex t : AllocatedTiles()) {
    const int x0 = t.x * tile_size(), y0 = t.y * tile_size();
    if (!any) {
      b = {x0, y0, x0 + tile_size(), y0 + tile_size()};
      any = true;
    } else {
      b.min_x = std::min(b.min_x, x0);
      b.min_y = std::min(b.min_y, y0);
      b.max_x = std::max(b.max_x, x0 + tile_size());
      b.max_y = std::max(b.max_y, y0 + tile_size());
    }
  }
  return b;
}

CellBounds VoteGrid::KnownBounds() const {
  CellBounds b;
  bool any = false;
  const int T = tile_size();
  for (const CellIndex t : AllocatedTiles()) {
    const std::int8_t* data = FindTile(t.x, t.y);
    for (int y = 0; y < T; ++y) {
      for (int x = 0; x < T; ++x) {
        if (Classify(data[y * T + x]) == CellState::kUnknown) continue;
        const int cx = t.x * T + x, cy = t.y * T + y;
        if (!any) {
          b = {cx, cy, cx + 1, cy + 1};
          any = true;
        } else {
          b.min_x = std::min(b.min_x, cx);
          b.min_y = std::min(b.min_y, cy);
          b.max_x = std::max(b.max_x, cx + 1);
          b.max_y = std::max(b.max_y, cy + 1);
        }
      }
    }
  }
  return b;
}

std::vector<std::int8_t> VoteGrid::VotesIn(const CellBounds& bounds) const {
  std::vector<std::int8_t> out(static_cast<std::size_t>(bounds.width()) * bounds.height(), 0);
  if (bounds.empty()) return out;
  const int T = tile_size();
  const int w = bounds.width();
  // Walk tile by tile so each tile is looked up once.
  const int tx0 = bounds.min_x >> tile_shift_, tx1 = (bounds.max_x - 1) >> tile_shift_;
  const int ty0 = bounds.min_y >> tile_shift_, ty1 = (bounds.max_y - 1) >> tile_shift_;
  for (int ty = ty0; ty <= ty1; ++ty) {
    for (int tx = tx0; tx <= tx1; ++tx) {
      const std::int8_t* data = FindTile(tx, ty);
      if (!data) continue;
      const int cx0 = std::max(bounds.min_x, tx * T), cx1 = std::min(bounds.max_x, (tx + 1) * T);
      const int cy0 = std::max(bounds.min_y, ty * T), cy1 = std::min(bounds.max_y, (ty + 1) * T);
      for (int cy = cy0; cy < cy1; ++cy) {
        std::memcpy(&out[static_cast<std::size_t>(cy - bounds.min_y) * w + (cx0 - bounds.min_x)],
                    &data[(cy - ty * T) * T + (cx0 - tx * T)], static_cast<std::size_t>(cx1 - cx0));
      }
    }
  }
  return out;
}

OccupancyGrid VoteGrid::ToOccupancyGrid() const { return ToOccupancyGrid(AllocatedBounds()); }

OccupancyGrid VoteGrid::ToOccupancyGrid(const CellBounds& bounds) const {
  const double res = options_.resolution_m;
  GridGeometry g{bounds.width(),
                 bounds.height(),
                 res,
                 {anchor_.x + bounds.min_x * res, anchor_.y + bounds.min_y * res}};
  OccupancyGrid grid(g);
  const std::vector<std::int8_t> votes = VotesIn(bounds);
  auto& cells = grid.mutable_cells();
  // Lookup table over the int8 range: classification without branches per cell.
  CellState table[256];
  for (int v = -128; v < 128; ++v) table[static_cast<std::uint8_t>(v)] = Classify(v);
  for (std::size_t i = 0; i < votes.size(); ++i) {
    cells[i] = table[static_cast<std::uint8_t>(votes[i])];
  }
  return grid;
}

std::size_t VoteGrid::BytesAllocated() const {
  return tile_count_ * static_cast<std::size_t>(tile_size()) * tile_size() +
         tiles_.size() * sizeof(tiles_[0]) + sizeof(*this);
}

VoteGridStats VoteGrid::Stats() const {
  VoteGridStats s;
  s.tiles = tile_count_;
  const int T = tile_size();
  for (const CellIndex t : AllocatedTiles()) {
    const std::int8_t* data = FindTile(t.x, t.y);
    for (int i = 0; i < T * T; ++i) {
      const int v = data[i];
      switch (Classify(v)) {
        case CellState::kFree:
          ++s.free_cells;
          break;
        case CellState::kOccupied:
          ++s.occupied_cells;
          break;
        case CellState::kUnknown:
          s.unknown_voted_cells += v != 0;
          break;
      }
    }
  }
  s.bytes_allocated = BytesAllocated();
  const double mapped_m2 = static_cast<double>(s.free_cells + s.occupied_cells) *
                           options_.resolution_m * options_.resolution_m;
  s.bytes_per_mapped_m2 = mapped_m2 > 0 ? s.bytes_allocated / mapped_m2 : 0;
  return s;
}

Expected<VoteGrid> VoteGrid::FromOccupancyGrid(const OccupancyGrid& map,
                                               const VoteGridOptions& options) {
  if (auto ok = Validate(options); !ok) return tl::unexpected(ok.error());
  if (auto ok = Validate(map.geometry()); !ok) return tl::unexpected(ok.error());
  if (std::abs(map.resolution_m() - options.resolution_m) > 1e-9 * options.resolution_m) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "map resolution {} m differs from the vote grid's {} m", map.resolution_m(),
                     options.resolution_m);
  }
  VoteGrid grid(options, map.geometry().origin);
  for (int y = 0; y < map.height(); ++y) {
    for (int x = 0; x < map.width(); ++x) {
      switch (map.at(x, y)) {
        case CellState::kFree:
          grid.SetVote({x, y}, options.max_vote);
          break;
        case CellState::kOccupied:
          grid.SetVote({x, y}, options.min_vote);
          break;
        case CellState::kUnknown:
          break;
      }
    }
  }
  return grid;
}

}  // namespace floornav::mapping
