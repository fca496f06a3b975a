// Test-only: global localization trials on a real laser log, as a robot that starts lost would
// run them. A local map is drawn from a stretch of the RAW log (consecutive scans placed by the
// log's own odometry, in the frame of the stretch's first odometry pose) and matched against the
// map built from the SLAM-corrected log; the truth is the corrected pose of the stretch's first
// scan. The corrected log is a subsample of the raw one with the same range readings (printed
// to the centimetre) but its own clock, so every corrected scan is first paired with its raw
// scan.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/localization/testing/localization_testing.h"
#include "floornav/localization/testing/scan_matching.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::localization::testing {

struct PairingOptions {
  // Two scans are the same when every beam differs by at most this (the corrected logs print
  // ranges to 0.01 m, the raw ones to 0.001 m).
  double range_tolerance_m = 0.006;
  // A corrected scan's raw scan is searched this far either side of its expected raw time.
  double search_window_s = 0.5;
  // The corrected scans tried, from the first on, to find the first pair that aligns the clocks.
  int clock_search_scans = 20;
  // Fewer paired corrected scans than this fraction is an error (the logs do not belong together).
  double min_paired_fraction = 0.95;
};

template <class V>
void VisitFields(PairingOptions& o, V& v) {
  v("range_tolerance_m", o.range_tolerance_m);
  v("search_window_s", o.search_window_s);
  v("clock_search_scans", o.clock_search_scans);
  v("min_paired_fraction", o.min_paired_fraction);
}

struct ScanPairing {
  std::vector<int> raw_index;  // per corrected scan: its raw scan, or -1 when none was found
  double clock_offset_s = 0;   // raw time - corrected time, from the first pair
  int paired = 0;              // corrected scans with a raw scan
};

// True when the two range vectors have the same length and agree beam by beam within tolerance.
bool SameRanges(const std::vector<double>& a, const std::vector<double>& b, double tolerance_m);

// Pairs every corrected scan with its raw scan: the first corrected scan (of the first
// clock_search_scans) found anywhere in the raw log (its closest raw scan) fixes the clock
// offset, then each corrected scan is searched near its expected raw time (the nearest
// identical scan wins). The raw scans stay in the log's order (stretches follow it); their
// timestamps need not be sorted. kInvalidArgument when a log is empty, no scan pairs up to
// align the clocks, or fewer than min_paired_fraction of the corrected scans pair up (the
// message says how many).
Expected<ScanPairing> PairScans(const std::vector<LaserScan>& corrected,
                                const std::vector<LaserScan>& raw, const PairingOptions& options);

// A raw log, its corrected log and their pairing.
struct PairedLog {
  std::vector<LaserScan> raw;
  std::vector<LaserScan> corrected;
  ScanPairing pairing;
};

// Reads both logs (ReadCarmenLog) and pairs them; errors name the file or the pairing.
Expected<PairedLog> LoadPairedLog(const std::string& raw_path, const std::string& corrected_path,
                                  const PairingOptions& options = {});

struct StretchOptions {
  // A stretch is every raw scan from the raw scan of corrected scan i to that of corrected scan
  // i + corrected_scans - 1 (the corrected logs keep a scan after every half metre to a metre of
  // travel or a few tens of degrees of turning, so this measures motion, not time). Chosen on
  // the logs' tune halves among 5, 7, 10 and 14 (longer stretches gather more odometry drift).
  int corrected_scans = 5;
  double resolution_m = 0.05;
  double max_range_m = 12.0;  // longer ranges are no return (BuildLocalMap)
  // How the stretch's scans are placed (ParseLocalMapKind): "odometry", by the raw odometry
  // alone; "scan_matched", by incremental scan matching with the odometry as the prior
  // (ScanMatchedPoses, with scan_match).
  std::string local_map = "odometry";
  ScanMatchOptions scan_match;
};

// The scan-matched kind's stretch length in the eval study (corrected_scans), chosen on the
// logs' tune halves among 5, 7, 10 and 14 with the scan-matching defaults: scan matching keeps
// the drift down, so a longer stretch gathers more of the building without smearing (the
// odometry kind keeps StretchOptions' 5).
inline constexpr int kScanMatchedCorrectedScans = 14;

template <class V>
void VisitFields(StretchOptions& o, V& v) {
  v("corrected_scans", o.corrected_scans);
  v("resolution_m", o.resolution_m);
  v("max_range_m", o.max_range_m);
  v("local_map", o.local_map);
  v("scan_match", o.scan_match);
}

enum class LocalMapKind { kOdometry, kScanMatched };

// "odometry" / "scan_matched" (StretchOptions::local_map); kInvalidArgument otherwise.
Expected<LocalMapKind> ParseLocalMapKind(const std::string& name);

// The halves of a log in time: the midpoint of the raw log's earliest and latest timestamps splits
// it; a stretch belongs to a half when its first and last raw scans do (stretches across it to
// neither).
enum class LogHalf { kFirst, kSecond };

// "first_half" / "second_half" (the splits file's names); kInvalidArgument otherwise.
Expected<LogHalf> ParseLogHalf(const std::string& name);

// The corrected scans that start a stretch lying wholly in `half`, both its ends paired, in
// time order.
std::vector<std::size_t> StretchStarts(const PairedLog& log, const StretchOptions& options,
                                       LogHalf half);

struct LogTrial {
  Pose2 T_global_local;  // the truth: the corrected pose of the stretch's first scan
  mapping::OccupancyGrid local;
};

// The local map of the stretch starting at corrected scan `first` (one of StretchStarts), drawn
// from the raw scans in the frame of the first raw pose: at their odometry poses, or at their
// scan-matched poses (options.local_map, which must be a kind ParseLocalMapKind knows).
LogTrial MakeRawLogTrial(const PairedLog& log, std::size_t first, const StretchOptions& options);

// Every step-th of `starts`, then (max_count > 0) at most max_count of those, spread evenly.
std::vector<std::size_t> SelectStretches(const std::vector<std::size_t>& starts, int step,
                                         int max_count);

// What the matches of a set of stretches came to (right and wrong as Classify says; the rest
// was not localized or ambiguous).
struct LogTally {
  // A confidently wrong pose farther than this from the truth (or turned more) is "far": a
  // different place, rather than the right place missed by a local map smeared by drift.
  static constexpr double kFarM = 0.5;
  static constexpr double kFarDeg = 10.0;
  int trials = 0;
  int right = 0;
  int wrong = 0;
  int wrong_far = 0;                       // of the wrong, those beyond kFarM or kFarDeg
  std::vector<double> localized_errors_m;  // position error of every localized result
  int unsure() const { return trials - right - wrong; }
};

// Draws the stretch of each start once and matches it with every matcher; one tally per
// matcher. Errors: an unknown options.local_map, a matcher's (naming the stretch).
Expected<std::vector<LogTally>> RunRawLogTrials(const PairedLog& log,
                                                const std::vector<std::size_t>& starts,
                                                const StretchOptions& options,
                                                const std::vector<const MapMatcher*>& matchers);

}  // namespace floornav::localization::testing
