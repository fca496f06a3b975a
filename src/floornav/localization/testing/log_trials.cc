#include "floornav/localization/testing/log_trials.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "floornav/core/check.h"
#include "floornav/localization/testing/window_trials.h"

namespace floornav::localization::testing {
namespace {

// The raw scans' indices in time order (a log's scans are in the order they were recorded, but
// a few carry a timestamp up to a second off).
std::vector<int> TimeOrder(const std::vector<LaserScan>& raw) {
  std::vector<int> order(raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return raw[a].timestamp_s < raw[b].timestamp_s; });
  return order;
}

// The raw scan identical to `scan` whose time is nearest to expected_s, within window_s; -1 if
// none. `order` is TimeOrder(raw).
int FindNear(const LaserScan& scan, const std::vector<LaserScan>& raw,
             const std::vector<int>& order, double expected_s, double window_s,
             double tolerance_m) {
  const auto lower = std::lower_bound(order.begin(), order.end(), expected_s - window_s,
                                      [&](int i, double t) { return raw[i].timestamp_s < t; });
  int best = -1;
  double best_dt = 0;
  for (auto it = lower; it != order.end() && raw[*it].timestamp_s <= expected_s + window_s; ++it) {
    if (!SameRanges(scan.ranges_m, raw[*it].ranges_m, tolerance_m)) continue;
    const double dt = std::abs(raw[*it].timestamp_s - expected_s);
    if (best < 0 || dt < best_dt) {
      best = *it;
      best_dt = dt;
    }
  }
  return best;
}

// The raw scan closest to `scan` (smallest largest beam difference) among those identical to it
// within tolerance_m, searched through the whole log; -1 if none.
int FindAnywhere(const LaserScan& scan, const std::vector<LaserScan>& raw, double tolerance_m) {
  int best = -1;
  double best_difference = 0;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    if (!SameRanges(scan.ranges_m, raw[i].ranges_m, tolerance_m)) continue;
    double difference = 0;
    for (std::size_t k = 0; k < scan.ranges_m.size(); ++k) {
      difference = std::max(difference, std::abs(scan.ranges_m[k] - raw[i].ranges_m[k]));
    }
    if (best < 0 || difference < best_difference) {
      best = static_cast<int>(i);
      best_difference = difference;
    }
  }
  return best;
}

// Halfway between the raw log's earliest and latest timestamps.
double MidTime(const PairedLog& log) {
  const auto [lo, hi] = std::minmax_element(
      log.raw.begin(), log.raw.end(),
      [](const LaserScan& a, const LaserScan& b) { return a.timestamp_s < b.timestamp_s; });
  return 0.5 * (lo->timestamp_s + hi->timestamp_s);
}

}  // namespace

bool SameRanges(const std::vector<double>& a, const std::vector<double>& b, double tolerance_m) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (!(std::abs(a[k] - b[k]) <= tolerance_m)) return false;
  }
  return true;
}

Expected<ScanPairing> PairScans(const std::vector<LaserScan>& corrected,
                                const std::vector<LaserScan>& raw, const PairingOptions& o) {
  if (corrected.empty() || raw.empty()) {
    return MakeError(ErrorCode::kInvalidArgument, "cannot pair scans: {} corrected, {} raw scans",
                     corrected.size(), raw.size());
  }
  ScanPairing p;
  p.raw_index.assign(corrected.size(), -1);
  // Align the clocks on the first corrected scan found in the raw log.
  const std::size_t tries =
      std::min(corrected.size(), static_cast<std::size_t>(o.clock_search_scans));
  bool aligned = false;
  for (std::size_t j = 0; j < tries && !aligned; ++j) {
    const int i = FindAnywhere(corrected[j], raw, o.range_tolerance_m);
    if (i < 0) continue;
    p.clock_offset_s = raw[i].timestamp_s - corrected[j].timestamp_s;
    aligned = true;
  }
  if (!aligned) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "cannot pair scans: none of the first {} corrected scans has identical ranges "
                     "in the {} raw scans (not the same log?)",
                     tries, raw.size());
  }
  const std::vector<int> order = TimeOrder(raw);
  for (std::size_t j = 0; j < corrected.size(); ++j) {
    const double expected = corrected[j].timestamp_s + p.clock_offset_s;
    p.raw_index[j] =
        FindNear(corrected[j], raw, order, expected, o.search_window_s, o.range_tolerance_m);
    p.paired += p.raw_index[j] >= 0;
  }
  if (p.paired < o.min_paired_fraction * static_cast<double>(corrected.size())) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "only {} of {} corrected scans pair up with a raw scan (at least {:.0f} % "
                     "needed; clock offset {:.3f} s, window {} s)",
                     p.paired, corrected.size(), 100 * o.min_paired_fraction, p.clock_offset_s,
                     o.search_window_s);
  }
  return p;
}

Expected<PairedLog> LoadPairedLog(const std::string& raw_path, const std::string& corrected_path,
                                  const PairingOptions& options) {
  PairedLog log;
  auto raw = ReadCarmenLog(raw_path);
  if (!raw) return tl::unexpected(raw.error());
  auto corrected = ReadCarmenLog(corrected_path);
  if (!corrected) return tl::unexpected(corrected.error());
  auto pairing = PairScans(*corrected, *raw, options);
  if (!pairing) {
    return tl::unexpected(Annotate(pairing.error(), raw_path + " and " + corrected_path));
  }
  log.raw = std::move(*raw);
  log.corrected = std::move(*corrected);
  log.pairing = std::move(*pairing);
  return log;
}

Expected<LocalMapKind> ParseLocalMapKind(const std::string& name) {
  if (name == "odometry") return LocalMapKind::kOdometry;
  if (name == "scan_matched") return LocalMapKind::kScanMatched;
  return MakeError(ErrorCode::kInvalidArgument,
                   "unknown local map kind '{}' (odometry or scan_matched)", name);
}

Expected<LogHalf> ParseLogHalf(const std::string& name) {
  if (name == "first_half") return LogHalf::kFirst;
  if (name == "second_half") return LogHalf::kSecond;
  return MakeError(ErrorCode::kInvalidArgument, "unknown log half '{}' (first_half or second_half)",
                   name);
}

std::vector<std::size_t> StretchStarts(const PairedLog& log, const StretchOptions& o,
                                       LogHalf half) {
  FLOORNAV_CHECK(o.corrected_scans >= 1);
  std::vector<std::size_t> starts;
  if (log.raw.empty()) return starts;
  const double mid = MidTime(log);
  const auto& index = log.pairing.raw_index;
  const std::size_t span = static_cast<std::size_t>(o.corrected_scans);
  for (std::size_t j = 0; j + span <= index.size(); ++j) {
    const int a = index[j], b = index[j + span - 1];
    if (a < 0 || b < 0 || b < a) continue;
    const bool first = log.raw[b].timestamp_s < mid;
    const bool second = log.raw[a].timestamp_s >= mid;
    if ((half == LogHalf::kFirst && first) || (half == LogHalf::kSecond && second)) {
      starts.push_back(j);
    }
  }
  return starts;
}

LogTrial MakeRawLogTrial(const PairedLog& log, std::size_t first, const StretchOptions& o) {
  FLOORNAV_CHECK(o.corrected_scans >= 1);
  const auto& index = log.pairing.raw_index;
  FLOORNAV_CHECK(first + o.corrected_scans <= index.size());
  const int a = index[first], b = index[first + o.corrected_scans - 1];
  FLOORNAV_CHECK(a >= 0 && b >= a);
  const auto kind = ParseLocalMapKind(o.local_map);
  FLOORNAV_CHECK(kind.has_value());
  LogTrial trial;
  trial.T_global_local = log.corrected[first].laser_pose;
  if (*kind == LocalMapKind::kOdometry) {
    trial.local =
        BuildLocalMap(log.raw, a, b + 1, log.raw[a].laser_pose, o.resolution_m, o.max_range_m);
  } else {
    trial.local =
        BuildScanMatchedMap(log.raw, a, b + 1, o.scan_match, o.resolution_m, o.max_range_m);
  }
  return trial;
}

std::vector<std::size_t> SelectStretches(const std::vector<std::size_t>& starts, int step,
                                         int max_count) {
  FLOORNAV_CHECK(step >= 1);
  std::vector<std::size_t> every;
  for (std::size_t k = 0; k < starts.size(); k += static_cast<std::size_t>(step)) {
    every.push_back(starts[k]);
  }
  if (max_count <= 0 || every.size() <= static_cast<std::size_t>(max_count)) return every;
  std::vector<std::size_t> few;
  for (std::size_t k = 0; k < static_cast<std::size_t>(max_count); ++k) {
    // The middles of max_count equal parts.
    few.push_back(every[(2 * k + 1) * every.size() / (2 * static_cast<std::size_t>(max_count))]);
  }
  return few;
}

Expected<std::vector<LogTally>> RunRawLogTrials(const PairedLog& log,
                                                const std::vector<std::size_t>& starts,
                                                const StretchOptions& options,
                                                const std::vector<const MapMatcher*>& matchers) {
  auto kind = ParseLocalMapKind(options.local_map);
  if (!kind) return tl::unexpected(kind.error());
  std::vector<LogTally> tallies(matchers.size());
  for (const std::size_t first : starts) {
    const LogTrial trial = MakeRawLogTrial(log, first, options);
    for (std::size_t p = 0; p < matchers.size(); ++p) {
      auto r = matchers[p]->Match(trial.local);
      if (!r) return tl::unexpected(Annotate(r.error(), fmt::format("stretch at scan {}", first)));
      const WindowOutcome outcome = Classify(*r, trial.T_global_local);
      LogTally& t = tallies[p];
      ++t.trials;
      t.right += outcome.right;
      t.wrong += outcome.wrong;
      t.wrong_far += outcome.wrong &&
                     (outcome.error_m > LogTally::kFarM || outcome.error_deg > LogTally::kFarDeg);
      if (r->status == LocalizationResult::kLocalized)
        t.localized_errors_m.push_back(outcome.error_m);
    }
  }
  return tallies;
}

}  // namespace floornav::localization::testing
