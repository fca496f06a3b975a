#include "floornav/app/bench_runner.h"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>

#include "floornav/core/json_text.h"
#include "floornav/core/log.h"

namespace floornav::app {
namespace fs = std::filesystem;

std::string DefaultBenchDir() {
  if (const char* env = std::getenv("FLOORNAV_BENCH_DIR")) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (const auto& candidate :
         {exe.parent_path() / "bench", exe.parent_path().parent_path() / "bench"}) {
      if (fs::is_directory(candidate, ec)) return candidate.string();
    }
  }
  return FLOORNAV_DEFAULT_BENCH_DIR;
}

namespace {

Expected<std::string> RunAndCapture(const std::string& command) {
  std::FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return MakeError(ErrorCode::kIo, "cannot run {}", command);
  std::string out;
  char buffer[4096];
  while (std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) out.append(buffer, n);
  const int status = ::pclose(pipe);
  if (status != 0) return MakeError(ErrorCode::kIo, "{} exited with status {}", command, status);
  return out;
}

// Google Benchmark writes a counter it cannot compute (the coefficient of variation of a
// counter whose mean is 0) as a bare NaN or Infinity, which JSON has no word for: null instead.
std::string WithNonFiniteAsNull(const std::string& json) {
  static const std::regex non_finite(R"(:\s*-?(NaN|nan|Infinity|inf)\b)");
  return std::regex_replace(json, non_finite, ": null");
}

// A benchmark's name split at its first '/': the family ("x.peer_grid") and the arguments
// ("/10/iterations:3", or empty).
struct NameParts {
  std::string family, args;
};
NameParts SplitName(const std::string& name) {
  const std::size_t slash = name.find('/');
  if (slash == std::string::npos) return {name, ""};
  return {name.substr(0, slash), name.substr(slash)};
}

// A peer's family is its case's family followed by ".peer" or ".peer_<what>"; returns the
// case's family, or nothing when `family` names no peer.
std::optional<std::string> PeerOf(const std::string& family) {
  const std::size_t at = family.rfind(".peer");
  if (at == std::string::npos) return std::nullopt;
  const std::string tail = family.substr(at + 5);
  if (!tail.empty() && tail.front() != '_') return std::nullopt;
  return family.substr(0, at);
}

bool IsPeer(const std::string& name) { return PeerOf(SplitName(name).family).has_value(); }

// The peers of `name`: same family with a peer suffix, and the same arguments (a peer may add a
// fixed iteration count of its own: "x.peer/10/iterations:3" for "x/10").
std::vector<std::string> PeersOf(const std::string& name, const std::vector<std::string>& order) {
  const NameParts ours = SplitName(name);
  std::vector<std::string> peers;
  for (const auto& candidate : order) {
    const NameParts parts = SplitName(candidate);
    const auto of = PeerOf(parts.family);
    if (!of || *of != ours.family) continue;
    if (parts.args == ours.args || parts.args.starts_with(ours.args + "/")) {
      peers.push_back(candidate);
    }
  }
  return peers;
}

std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'')
      q += "'\\''";
    else
      q += c;
  }
  return q + "'";
}

}  // namespace

Expected<std::vector<BenchRow>> RunBenchmarks(const BenchOptions& options) {
  std::error_code ec;
  if (!fs::is_directory(options.bench_dir, ec)) {
    return MakeError(ErrorCode::kNotFound,
                     "benchmark folder {} not found (build with FLOORNAV_BUILD_BENCHMARKS=ON)",
                     options.bench_dir);
  }
  std::vector<fs::path> binaries;
  for (const auto& entry : fs::directory_iterator(options.bench_dir)) {
    const auto name = entry.path().filename().string();
    if (entry.is_regular_file() && name.size() > 6 && name.ends_with("_bench")) {
      binaries.push_back(entry.path());
    }
  }
  std::sort(binaries.begin(), binaries.end());
  std::vector<BenchRow> rows;
  for (const auto& binary : binaries) {
    spdlog::info("running {}", binary.string());
    std::fprintf(stderr, "bench: %s\n", binary.filename().c_str());
    // One repetition has no aggregates: its single run is the median.
    const bool single_run = options.repetitions == 1;
    std::string command = ShellQuote(binary.string()) + " --benchmark_format=json" +
                          (single_run ? "" : " --benchmark_report_aggregates_only=true") +
                          fmt::format(" --benchmark_repetitions={}", options.repetitions) +
                          fmt::format(" --benchmark_min_time={}", options.min_time_s);
    if (!options.filter.empty()) command += " --benchmark_filter=" + ShellQuote(options.filter);
    command += " 2>/dev/null";
    auto output = RunAndCapture(command);
    if (!output) return tl::unexpected(output.error());
    // A filter that matches nothing in a binary leaves its output empty: nothing to report.
    if (!options.filter.empty() && output->find_first_not_of(" \t\r\n") == std::string::npos)
      continue;
    nlohmann::json doc;
    try {
      doc = nlohmann::json::parse(WithNonFiniteAsNull(*output));
    } catch (const nlohmann::json::exception& e) {
      return MakeError(ErrorCode::kParse, "{}: unreadable benchmark output: {}",
                       binary.filename().string(), e.what());
    }
    std::map<std::string, BenchRow> medians;
    std::vector<std::string> order;
    for (const auto& b : doc.value("benchmarks", nlohmann::json::array())) {
      if (single_run ? b.value("run_type", "") != "iteration"
                     : b.value("aggregate_name", "") != "median")
        continue;
      BenchRow row;
      row.binary = binary.filename().string();
      row.name = b.value("run_name", b.value("name", ""));
      row.median = b.value("real_time", 0.0);
      row.unit = b.value("time_unit", "ns");
      row.label = b.value("label", "");
      if (!medians.count(row.name)) order.push_back(row.name);
      medians[row.name] = row;
    }
    for (const auto& name : order) {
      if (IsPeer(name)) continue;
      BenchRow row = medians[name];
      for (const auto& peer_name : PeersOf(name, order)) {
        const BenchRow& peer = medians[peer_name];
        if (peer.unit != row.unit) {
          return MakeError(ErrorCode::kInternal, "{}: peer {} uses another time unit", name,
                           peer_name);
        }
        row.peers.push_back({peer_name, peer.median, peer.label});
      }
      rows.push_back(row);
    }
  }
  if (rows.empty() && !options.filter.empty())
    return MakeError(ErrorCode::kNotFound, "no benchmark matches --filter '{}'", options.filter);
  return rows;
}

std::string FormatBenchTable(const std::vector<BenchRow>& rows) {
  std::size_t width = 4;
  for (const auto& r : rows) {
    width = std::max(width, r.name.size());
    for (const auto& p : r.peers) width = std::max(width, p.name.size() + 2);
  }
  std::string out = fmt::format("{:<{}}  {:>12}  {:>4}  {:>12}  {:>8}  {}\n", "name", width,
                                "median", "unit", "peer median", "peer/us", "notes");
  for (const auto& r : rows) {
    out += fmt::format("{:<{}}  {:>12.4g}  {:>4}  {:>12}  {:>8}  {}\n", r.name, width, r.median,
                       r.unit, "-", "-", r.label);
    // One line per peer under its case, named by what the peer does.
    for (const auto& p : r.peers) {
      out += fmt::format("{:<{}}  {:>12}  {:>4}  {:>12.4g}  {:>7.2f}x  {}\n", "  " + p.name, width,
                         "", r.unit, p.median, p.median / r.median,
                         p.label.empty() ? "peer" : "peer: " + p.label);
    }
  }
  return out;
}

std::string BenchRowsToJson(const std::vector<BenchRow>& rows) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& r : rows) {
    nlohmann::json j{{"binary", r.binary},
                     {"name", r.name},
                     {"median", r.median},
                     {"unit", r.unit},
                     {"label", r.label}};
    if (!r.peers.empty()) {
      j["peers"] = nlohmann::json::array();
      for (const auto& p : r.peers) {
        j["peers"].push_back({{"name", p.name},
                              {"median", p.median},
                              {"label", p.label},
                              {"ratio_peer_over_ours", p.median / r.median}});
      }
    }
    out.push_back(j);
  }
  return JsonText(out, 2) + "\n";
}

}  // namespace floornav::app
