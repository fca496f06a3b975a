// A hash map for the planner's per-lattice-point data (link cache slots, A* records).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace floornav::planning::internal {

// Open-addressing map from lattice ids (>= 0) to int32 values, linear probing, sized to the
// entries actually used (a dense array per lattice point would be tens of MB on a fine C-space).
// Clear() is O(1) (generation stamps).
class FlatIndex {
 public:
  // The value stored for key, or nullptr.
  std::int32_t* Find(std::int32_t key) {
    if (entries_.empty()) return nullptr;
    for (std::size_t i = Hash(key);; i = (i + 1) & mask_) {
      Entry& e = entries_[i];
      if (e.gen != gen_) return nullptr;
      if (e.key == key) return &e.value;
    }
  }
  // Inserts or overwrites.
  std::int32_t& Set(std::int32_t key, std::int32_t value) {
    if ((size_ + 1) * 2 > entries_.size()) Grow();
    for (std::size_t i = Hash(key);; i = (i + 1) & mask_) {
      Entry& e = entries_[i];
      if (e.gen != gen_) {
        e = {key, value, gen_};
        ++size_;
        return e.value;
      }
      if (e.key == key) {
        e.value = value;
        return e.value;
      }
    }
  }
  void Clear() {
    size_ = 0;
    if (++gen_ == 0) {  // wrapped: really clear
      std::fill(entries_.begin(), entries_.end(), Entry{});
      gen_ = 1;
    }
  }

 private:
  struct Entry {
    std::int32_t key = 0;
    std::int32_t value = 0;
    std::uint32_t gen = 0;
  };
  std::size_t Hash(std::int32_t key) const {
    return (static_cast<std::uint32_t>(key) * 2654435769u >> (32 - bits_)) & mask_;
  }
  void Grow() {
    std::vector<Entry> old;
    old.swap(entries_);
    bits_ = std::max(bits_ + 1, 10);
    entries_.assign(std::size_t{1} << bits_, Entry{});
    mask_ = entries_.size() - 1;
    const std::uint32_t old_gen = gen_;
    gen_ = 1;
    size_ = 0;
    for (const Entry& e : old) {
      if (e.gen == old_gen) Set(e.key, e.value);
    }
  }
  std::vector<Entry> entries_;
  std::size_t size_ = 0, mask_ = 0;
  int bits_ = 9;
  std::uint32_t gen_ = 1;
};

}  // namespace floornav::planning::internal
