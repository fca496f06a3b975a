// One plain entry point per parser, called by its libFuzzer target (fuzz_main.cc, built by
// `make fuzz` with clang) and by the regression test that replays fuzz/corpus/<target>/ and
// fuzz/crashes/<target>/ in every build (fuzz_corpus_test.cc). An entry feeds the bytes to the
// parser, checks the invariants a successful parse promises (FLOORNAV_CHECK: a failure is a
// crash the fuzzer reports) and returns 0. Entries do no file I/O.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace floornav::fuzz {

using Entry = int (*)(const std::uint8_t* data, std::size_t size);

int FuzzMapYaml(const std::uint8_t* data, std::size_t size);     // map_server YAML
int FuzzMapImage(const std::uint8_t* data, std::size_t size);    // PGM P2/P5, PNG, ... + modes
int FuzzCameraFile(const std::uint8_t* data, std::size_t size);  // floornav camera YAML
int FuzzIntrinsics(const std::uint8_t* data, std::size_t size);  // ROS ost.yaml, OpenCV YAML/XML
int FuzzWorldYaml(const std::uint8_t* data, std::size_t size);
int FuzzViewsCsv(const std::uint8_t* data, std::size_t size);
int FuzzMovingAiMap(const std::uint8_t* data, std::size_t size);
int FuzzMovingAiScen(const std::uint8_t* data, std::size_t size);
int FuzzVotes(const std::uint8_t* data, std::size_t size);
int FuzzConfig(const std::uint8_t* data, std::size_t size);  // config YAML + "--set " lines
int FuzzP2osStream(const std::uint8_t* data, std::size_t size);
int FuzzWebRequest(const std::uint8_t* data, std::size_t size);
int FuzzRecording(const std::uint8_t* data, std::size_t size);   // header and frame lines
int FuzzMcap(const std::uint8_t* data, std::size_t size);        // an MCAP file, in memory
int FuzzFoxgloveWs(const std::uint8_t* data, std::size_t size);  // a Foxglove client's bytes

struct Target {
  const char* name;  // the folder name under fuzz/corpus and fuzz/crashes
  Entry entry;
};
std::span<const Target> Targets();

inline std::string_view AsText(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace floornav::fuzz
