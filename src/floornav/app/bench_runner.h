// `floornav bench`: runs the project's Google Benchmark binaries and prints one table.
//
// Convention for a peer (a straightforward implementation of the same computation, for example
// with OpenCV): a benchmark named "<case>.peer" or "<case>.peer_<what>" (a case with several
// peers names each by what it does) is a peer of "<case>", measured in the same run; the table
// shows the medians and the ratio peer / ours, one line per peer.
#pragma once

#include <string>
#include <vector>

#include "floornav/core/error.h"

namespace floornav::app {

struct BenchPeer {
  std::string name;  // the peer benchmark's own name ("<case>.peer_<what>")
  double median = 0;
  std::string label;
};

struct BenchRow {
  std::string binary;
  std::string name;
  double median = 0;
  std::string unit;
  std::string label;
  std::vector<BenchPeer> peers;  // in the order the binary ran them
};

struct BenchOptions {
  std::string bench_dir;  // folder of *_bench binaries
  std::string filter;     // passed as --benchmark_filter
  int repetitions = 5;
  double min_time_s = 0.05;
};

// The folder of the benchmark binaries beside this build of floornav.
std::string DefaultBenchDir();
Expected<std::vector<BenchRow>> RunBenchmarks(const BenchOptions& options);
std::string FormatBenchTable(const std::vector<BenchRow>& rows);
std::string BenchRowsToJson(const std::vector<BenchRow>& rows);

}  // namespace floornav::app
