// `floornav bench`: runs the project's Google Benchmark binaries and prints one table.
//
// Convention for a peer (a straightforward implementation of the same computation, for example
// with OpenCV): a benchmark named "<case>.peer" is the peer of "<case>", measured in the same
// run; the table shows both medians and the ratio peer / ours.
#pragma once

#include <string>
#include <vector>

#include "floornav/core/error.h"

namespace floornav::app {

struct BenchRow {
  std::string binary;
  std::string name;
  double median = 0;
  std::string unit;
  std::string label;
  bool has_peer = false;
  double peer_median = 0;
  std::string peer_label;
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
