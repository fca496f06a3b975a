// The fixed tune/validation splits of every data set (eval/splits.yaml at the repository root):
// parameters are chosen on `tune` only, reported figures are the `validation` figures.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "floornav/core/error.h"

namespace floornav::eval {

// One data set's two halves.
template <class T>
struct SplitHalves {
  std::vector<T> tune;
  std::vector<T> validation;
  // "tune" or "validation" (a bug otherwise).
  const std::vector<T>& Get(const std::string& split) const;
};

// A range of simulator seeds, both ends included.
struct SeedRange {
  std::uint64_t first = 0;
  std::uint64_t last = 0;
};

struct Splits {
  std::string source;               // the file it was read from (for reports)
  SplitHalves<int> hospital_floor;  // photo numbers N of floorN.png, ranges expanded
  SplitHalves<std::string> maps;    // folders under maps/
  std::map<std::string, SplitHalves<std::string>> logs;  // log name -> "first_half"/...
  SplitHalves<std::string> moving_ai;                    // "family/name" under planning/maps/
  SeedRange tune_seeds;
  SeedRange validation_seeds;
  SplitHalves<std::string> worlds;  // "office" or folders under maps/
  const SeedRange& Seeds(const std::string& split) const;
};

// The names a split may have.
inline constexpr const char* kSplitNames[] = {"tune", "validation"};

// The compiled-in default path of the splits file (the repository's eval/splits.yaml).
std::string DefaultSplitsPath();

// Reads and checks a splits file. kNotFound / kIo when it cannot be read; kParse or kConfig
// naming the file and the field for malformed YAML, an unknown key, a missing half, a bad range
// ("a-b" with a <= b), or an item on both sides.
Expected<Splits> LoadSplits(const std::string& path);
// The same on YAML text; `source` names it in errors.
Expected<Splits> ParseSplits(const std::string& text, const std::string& source);

}  // namespace floornav::eval
