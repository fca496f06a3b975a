// The libFuzzer target of one entry point: FLOORNAV_FUZZ_ENTRY is set per target by
// fuzz/CMakeLists.txt (fuzz_map_yaml runs FuzzMapYaml, ...).
#include "fuzz_entries.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return floornav::fuzz::FLOORNAV_FUZZ_ENTRY(data, size);
}
