#include <cstdio>
#include <memory>

#include "floornav/app/bench_runner.h"
#include "floornav/app/command.h"

namespace floornav::app {
namespace {

FLOORNAV_COMMAND(bench, "bench",
                 "Run the benchmarks and print one table (peers measured in the same run)") {
  auto options = std::make_shared<BenchOptions>();
  options->bench_dir = DefaultBenchDir();
  cmd.add_option("--filter", options->filter, "only benchmarks matching this regex");
  cmd.add_option("--repetitions", options->repetitions, "repetitions per benchmark (median)")
      ->check(CLI::Range(1, 100));
  cmd.add_option("--bench-dir", options->bench_dir, "folder of the *_bench binaries");
  return [options](const GlobalOptions& globals) -> Expected<void> {
    auto rows = RunBenchmarks(*options);
    if (!rows) return tl::unexpected(rows.error());
    const std::string text = globals.json ? BenchRowsToJson(*rows) : FormatBenchTable(*rows);
    std::fputs(text.c_str(), stdout);
    return {};
  };
}

}  // namespace
}  // namespace floornav::app
