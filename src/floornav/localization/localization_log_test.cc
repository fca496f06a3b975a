// Real sensor data, the Intel and ACES logs against the maps built from their SLAM-corrected
// logs. Two kinds of local maps:
//   - from the RAW log (scans placed by the log's own odometry, as a robot that starts lost
//     would draw them) on the validation half of each log (eval/splits.yaml), the figure
//     `floornav eval` reports (localization/testing/log_trials.h);
//   - from the map's own corrected log (SLAM poses, the very scans the map was built from),
//     which says how well the matcher does when the local map is as good as it gets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "floornav/core/testing/test_support.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/localization/testing/localization_testing.h"
#include "floornav/localization/testing/log_trials.h"
#include "floornav/localization/testing/scan_matching.h"
#include "floornav/mapping/map_io.h"

namespace floornav::localization {
namespace {

bool Sanitized() { return std::getenv("FLOORNAV_SANITIZED") != nullptr; }

struct LogStats {
  int trials = 0;
  int success = 0;               // kLocalized within 0.15 m and 3 degrees
  int wrong_confident = 0;       // kLocalized but wrong
  int unsure = 0;                // ambiguous or not localized, and not a success
  std::vector<double> errors_m;  // of the localized results
  std::vector<double> errors_deg;
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * (v.size() - 1))];
}

LogStats RunLog(const std::string& log, const std::string& map, int scans_per_map, int step) {
  LogStats stats;
  auto scans = testing::ReadCarmenLog(::floornav::testing::DataPath(log).string());
  EXPECT_TRUE(scans) << scans.error().ToString();
  auto global = mapping::LoadRosMap(::floornav::testing::DataPath(map).string());
  EXPECT_TRUE(global) << global.error().ToString();
  if (!scans || !global) return stats;
  const MapMatcher matcher(*global, PaperProfile());
  for (std::size_t first = 0; first + scans_per_map <= scans->size(); first += step) {
    // The local map is drawn in the frame of the stretch's first laser pose, as a robot
    // starting there with no idea where it is would draw it.
    const Pose2 truth = (*scans)[first].laser_pose;
    const auto local =
        testing::BuildLocalMap(*scans, first, first + scans_per_map, truth, 0.05, 12.0);
    ++stats.trials;
    const auto r = matcher.Match(local);
    if (!r) {
      ADD_FAILURE() << r.error().ToString();
      continue;
    }
    const double err_m = Distance(r->T_global_local.translation(), truth.translation());
    const double err_deg =
        RadToDeg(std::abs(AngleDifference(r->T_global_local.yaw_rad, truth.yaw_rad)));
    const bool correct = err_m <= 0.15 && err_deg <= 3.0;
    if (std::getenv("FLOORNAV_VERBOSE") && !r->candidates.empty()) {
      const Candidate& c = r->candidates.front();
      const double second_agree = r->candidates.size() > 1 ? r->candidates[1].agreement : 0;
      std::printf("  %s %s agree %.2f frac %.2f conf %.2f seg %.1f vote %.1f agree2 %.2f n %d\n",
                  correct ? "RIGHT" : "WRONG", ToString(r->status), c.agreement, c.matched_fraction,
                  r->confidence, c.segment_score, c.angle_vote, second_agree, r->local_angles);
    }
    if (r->status == LocalizationResult::kLocalized) {
      stats.errors_m.push_back(err_m);
      stats.errors_deg.push_back(err_deg);
    }
    if (correct && r->status == LocalizationResult::kLocalized) {
      ++stats.success;
    } else if (r->status == LocalizationResult::kLocalized) {
      ++stats.wrong_confident;
      if (std::getenv("FLOORNAV_VERBOSE"))
        std::printf("  wrong: scan %zu err %.2f m %.1f deg conf %.2f\n", first, err_m, err_deg,
                    r->confidence);
    } else {
      ++stats.unsure;
    }
  }
  std::printf(
      "%s, %d scans per local map: %d trials: success %.1f%%, wrong-and-confident %.1f%%, "
      "ambiguous/not-localized %.1f%%; error of localized results: median %.3f m / %.2f deg, "
      "90%% %.3f m / %.2f deg, max %.2f m / %.1f deg\n",
      log.c_str(), scans_per_map, stats.trials, 100.0 * stats.success / stats.trials,
      100.0 * stats.wrong_confident / stats.trials, 100.0 * stats.unsure / stats.trials,
      Percentile(stats.errors_m, 0.5), Percentile(stats.errors_deg, 0.5),
      Percentile(stats.errors_m, 0.9), Percentile(stats.errors_deg, 0.9),
      Percentile(stats.errors_m, 1.0), Percentile(stats.errors_deg, 1.0));
  return stats;
}

TEST(LocalizationLogTest, CarmenReaderReadsTheCorrectedIntelLog) {
  FLOORNAV_REQUIRE_DATA("logs/corrected/intel-corrected.log.gz");
  auto scans = testing::ReadCarmenLog(
      ::floornav::testing::DataPath("logs/corrected/intel-corrected.log.gz").string());
  ASSERT_TRUE(scans) << scans.error().ToString();
  EXPECT_EQ(scans->size(), 910u);
  EXPECT_EQ(scans->front().ranges_m.size(), 180u);
}

TEST(LocalizationLogTest, MissingLogIsNotFound) {
  auto scans = testing::ReadCarmenLog("/nonexistent/log.gz");
  ASSERT_FALSE(scans);
  EXPECT_EQ(scans.error().code, ErrorCode::kNotFound);
}

// Local maps from the map's own corrected log (not the raw-odometry figure).
TEST(LocalizationLogTest, IntelStretchesOfTheMapsOwnCorrectedLogLocalize) {
  FLOORNAV_REQUIRE_DATA("logs/corrected/intel-corrected.log.gz");
  FLOORNAV_REQUIRE_DATA("maps/derived_intel/intel.yaml");
  const LogStats s = RunLog("logs/corrected/intel-corrected.log.gz",
                            "maps/derived_intel/intel.yaml", 10, Sanitized() ? 21 : 7);
  ASSERT_GT(s.trials, 0);
  EXPECT_GE(s.success, 0.7 * s.trials);
  EXPECT_LE(s.wrong_confident, 0.03 * s.trials);
}

// Local maps from the map's own corrected log (not the raw-odometry figure).
TEST(LocalizationLogTest, AcesStretchesOfTheMapsOwnCorrectedLogLocalize) {
  FLOORNAV_REQUIRE_DATA("logs/corrected/aces-corrected.log.gz");
  FLOORNAV_REQUIRE_DATA("maps/derived_aces/aces.yaml");
  const LogStats s = RunLog("logs/corrected/aces-corrected.log.gz", "maps/derived_aces/aces.yaml",
                            10, 4);  // all trials under the sanitizers too
  ASSERT_GT(s.trials, 0);
  EXPECT_GE(s.success, 0.55 * s.trials);
  EXPECT_LE(s.wrong_confident, 0.04 * s.trials);
}

// --- Raw logs paired with their corrected logs ---

// A synthetic raw log (random ranges to the millimetre, 10 scans a second) and a corrected log
// that keeps every fifth scan, its ranges rounded to the centimetre, on a clock of its own.
struct SyntheticLogs {
  std::vector<testing::LaserScan> raw, corrected;
};
SyntheticLogs MakeSyntheticLogs(int raw_scans) {
  SyntheticLogs logs;
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> mm(200, 9000);
  for (int i = 0; i < raw_scans; ++i) {
    testing::LaserScan s;
    for (int k = 0; k < 180; ++k) s.ranges_m.push_back(mm(rng) / 1000.0);
    s.timestamp_s = 5000.0 + 0.1 * i;
    logs.raw.push_back(s);
    if (i % 5 != 2) continue;
    for (double& r : s.ranges_m) r = std::round(r * 100) / 100;
    s.timestamp_s = 0.1 * i - 0.004;
    logs.corrected.push_back(s);
  }
  return logs;
}

TEST(LocalizationLogTest, PairingFindsEachCorrectedScansRawScan) {
  const SyntheticLogs logs = MakeSyntheticLogs(200);
  auto p = testing::PairScans(logs.corrected, logs.raw, {});
  ASSERT_TRUE(p) << p.error().ToString();
  EXPECT_EQ(p->paired, 40);
  EXPECT_NEAR(p->clock_offset_s, 5000.004, 1e-6);
  for (int j = 0; j < 40; ++j) EXPECT_EQ(p->raw_index[j], 5 * j + 2) << j;
}

TEST(LocalizationLogTest, PairingRefusesLogsThatDoNotPairUp) {
  SyntheticLogs logs = MakeSyntheticLogs(200);
  // A tenth of the corrected scans changed: 36 of 40 pair, below the 95 % needed.
  for (std::size_t j = 5; j < logs.corrected.size(); j += 10) logs.corrected[j].ranges_m[90] += 1;
  auto p = testing::PairScans(logs.corrected, logs.raw, {});
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(p.error().message.find("only 36 of 40"), std::string::npos) << p.error().message;
  // Scans recorded after the raw log ends: nothing aligns the clocks.
  const SyntheticLogs other = MakeSyntheticLogs(400);
  auto none = testing::PairScans(
      std::vector<testing::LaserScan>(other.corrected.begin() + 40, other.corrected.end()),
      logs.raw, {});
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("none of the first"), std::string::npos)
      << none.error().message;
}

TEST(LocalizationLogTest, StretchSelectionTakesEveryStepThenSpreadsEvenly) {
  const std::vector<std::size_t> starts = {10, 11, 12, 13, 14, 15, 16, 17, 18, 19};
  EXPECT_EQ(testing::SelectStretches(starts, 3, 0), (std::vector<std::size_t>{10, 13, 16, 19}));
  EXPECT_EQ(testing::SelectStretches(starts, 1, 2), (std::vector<std::size_t>{12, 17}));
  EXPECT_EQ(testing::SelectStretches(starts, 2, 10),
            (std::vector<std::size_t>{10, 12, 14, 16, 18}));
  EXPECT_TRUE(testing::SelectStretches({}, 1, 4).empty());
}

TEST(LocalizationLogTest, LogHalvesHaveTheSplitFilesNames) {
  EXPECT_EQ(testing::ParseLogHalf("first_half").value(), testing::LogHalf::kFirst);
  EXPECT_EQ(testing::ParseLogHalf("second_half").value(), testing::LogHalf::kSecond);
  auto bad = testing::ParseLogHalf("last_half");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kInvalidArgument);
}

TEST(LocalizationLogTest, LocalMapKindsHaveTheirNames) {
  EXPECT_EQ(testing::ParseLocalMapKind("odometry").value(), testing::LocalMapKind::kOdometry);
  EXPECT_EQ(testing::ParseLocalMapKind("scan_matched").value(),
            testing::LocalMapKind::kScanMatched);
  auto bad = testing::ParseLocalMapKind("slam");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(testing::StretchOptions{}.local_map, "odometry");
}

// --- Scan matching on a synthetic corridor ---

struct Segment {
  Point2 a, b;
};

// A 2 m wide corridor along x from -1 to 11 m, closed at both ends, with a 0.6 m deep alcove
// every 2 m on its left (so it has features along its length).
std::vector<Segment> AlcoveCorridor() {
  std::vector<Segment> w = {{{-1, -1}, {11, -1}}, {{-1, -1}, {-1, 1}}, {{11, -1}, {11, 1}}};
  double x = -1;
  for (double a = 0.5; a < 11; a += 2.0) {
    w.push_back({{x, 1}, {a, 1}});
    w.push_back({{a, 1}, {a, 1.6}});
    w.push_back({{a, 1.6}, {a + 0.8, 1.6}});
    w.push_back({{a + 0.8, 1.6}, {a + 0.8, 1}});
    x = a + 0.8;
  }
  w.push_back({{x, 1}, {11, 1}});
  return w;
}

// 180 beams over 180 degrees (CARMEN's fan) from `pose`; no return reads 20 m.
std::vector<double> CastScan(const std::vector<Segment>& walls, const Pose2& pose) {
  std::vector<double> ranges;
  for (int k = 0; k < 180; ++k) {
    const double a = pose.yaw_rad - kPi / 2 + k * kPi / 180;
    const Point2 d{std::cos(a), std::sin(a)};
    double best = 20.0;
    for (const Segment& s : walls) {
      const Point2 e = s.b - s.a, w = s.a - pose.translation();
      const double den = d.x * e.y - d.y * e.x;
      if (std::abs(den) < 1e-12) continue;
      const double t = (w.x * e.y - w.y * e.x) / den;  // along the beam
      const double u = (w.x * d.y - w.y * d.x) / den;  // along the segment
      if (t > 0 && u >= 0 && u <= 1) best = std::min(best, t);
    }
    ranges.push_back(best);
  }
  return ranges;
}

// The robot drives down the corridor in short steps, turning a little; its odometry over-reads
// every step's length and turn (the factors below). The scan-matched poses stay
// near the truth, the odometry's drift away, and the scan-matched map is sharper (fewer
// occupied cells for the same walls).
TEST(LocalizationLogTest, ScanMatchingUndoesOdometryDriftOnASyntheticCorridor) {
  const std::vector<Segment> walls = AlcoveCorridor();
  std::vector<testing::LaserScan> scans;
  std::vector<Pose2> truth;
  Pose2 odometry;
  for (int i = 0; i <= 40; ++i) {
    const Pose2 pose{0.1 * i, 0.2 * std::sin(0.1 * i), 0.1 * std::cos(0.1 * i)};
    if (i > 0) {
      const Pose2 step = Inverse(truth.back()) * pose;
      odometry = odometry * Pose2{1.05 * step.x, 1.05 * step.y, step.yaw_rad + DegToRad(0.4)};
    }
    truth.push_back(pose);
    testing::LaserScan s;
    s.ranges_m = CastScan(walls, pose);
    s.laser_pose = odometry;
    scans.push_back(s);
  }
  const testing::ScanMatchOptions options;
  const std::vector<Pose2> poses =
      testing::ScanMatchedPoses(scans, 0, scans.size(), options, 0.05, 12.0);
  ASSERT_EQ(poses.size(), scans.size());
  EXPECT_EQ(poses.front(), Pose2{});
  double matched_m = 0, matched_deg = 0, odometry_m = 0, odometry_deg = 0;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    const Pose2 t = Inverse(truth.front()) * truth[i];
    const Pose2 o = Inverse(scans.front().laser_pose) * scans[i].laser_pose;
    matched_m = std::max(matched_m, Distance(poses[i].translation(), t.translation()));
    matched_deg =
        std::max(matched_deg, RadToDeg(std::abs(AngleDifference(poses[i].yaw_rad, t.yaw_rad))));
    odometry_m = std::max(odometry_m, Distance(o.translation(), t.translation()));
    odometry_deg =
        std::max(odometry_deg, RadToDeg(std::abs(AngleDifference(o.yaw_rad, t.yaw_rad))));
  }
  std::printf("largest error: scan-matched %.3f m, %.2f deg; odometry %.3f m, %.2f deg\n",
              matched_m, matched_deg, odometry_m, odometry_deg);
  EXPECT_GT(odometry_m, 0.4);
  EXPECT_GT(odometry_deg, 15.0);
  EXPECT_LT(matched_m, 0.05);
  EXPECT_LT(matched_deg, 1.0);
  auto occupied = [](const mapping::OccupancyGrid& g) {
    int n = 0;
    for (int y = 0; y < g.height(); ++y)
      for (int x = 0; x < g.width(); ++x) n += g.at(x, y) == mapping::CellState::kOccupied;
    return n;
  };
  const int matched_cells =
      occupied(testing::BuildScanMatchedMap(scans, 0, scans.size(), options, 0.05, 12.0));
  const int odometry_cells = occupied(
      testing::BuildLocalMap(scans, 0, scans.size(), scans.front().laser_pose, 0.05, 12.0));
  EXPECT_LT(matched_cells, 0.8 * odometry_cells)
      << matched_cells << " scan-matched, " << odometry_cells << " odometry";
}

Expected<testing::PairedLog> LoadLog(const std::string& name) {
  return testing::LoadPairedLog(
      ::floornav::testing::DataPath("logs/raw/" + name + ".frombag.log.gz").string(),
      ::floornav::testing::DataPath("logs/corrected/" + name + "-corrected.log.gz").string());
}

// Every corrected scan of both logs has its raw scan, in the raw log's order; the halves of a
// log do not overlap.
TEST(LocalizationLogTest, RawLogsPairWithEveryCorrectedScan) {
  for (const char* name : {"intel", "aces"}) {
    SCOPED_TRACE(name);
    FLOORNAV_REQUIRE_DATA(std::string("logs/raw/") + name + ".frombag.log.gz");
    FLOORNAV_REQUIRE_DATA(std::string("logs/corrected/") + name + "-corrected.log.gz");
    auto log = LoadLog(name);
    ASSERT_TRUE(log) << log.error().ToString();
    EXPECT_EQ(log->corrected.size(), std::string(name) == "intel" ? 910u : 440u);
    EXPECT_EQ(log->pairing.paired, static_cast<int>(log->corrected.size()));
    for (std::size_t j = 0; j + 1 < log->corrected.size(); ++j) {
      ASSERT_LT(log->pairing.raw_index[j], log->pairing.raw_index[j + 1]) << j;
    }
    const testing::StretchOptions stretch;
    const auto first = testing::StretchStarts(*log, stretch, testing::LogHalf::kFirst);
    const auto second = testing::StretchStarts(*log, stretch, testing::LogHalf::kSecond);
    ASSERT_FALSE(first.empty());
    ASSERT_FALSE(second.empty());
    EXPECT_LE(first.back() + stretch.corrected_scans, second.front() + 1);
  }
}

// The default configuration on the validation half of a raw log, local maps of kind
// `local_map` (StretchOptions::local_map): every step-th stretch.
testing::LogTally RunRawValidation(const std::string& name, int step,
                                   const std::string& local_map) {
  auto log = LoadLog(name);
  EXPECT_TRUE(log) << log.error().ToString();
  auto global = mapping::LoadRosMap(
      ::floornav::testing::DataPath("maps/derived_" + name + "/" + name + ".yaml").string());
  EXPECT_TRUE(global) << global.error().ToString();
  if (!log || !global) return {};
  const MapMatcher matcher(*global, LocalizerOptions{});
  testing::StretchOptions stretch;
  stretch.local_map = local_map;
  if (local_map == "scan_matched") stretch.corrected_scans = testing::kScanMatchedCorrectedScans;
  const auto starts = testing::SelectStretches(
      testing::StretchStarts(*log, stretch, testing::LogHalf::kSecond), step, 0);
  auto tallies = testing::RunRawLogTrials(*log, starts, stretch, {&matcher});
  EXPECT_TRUE(tallies) << tallies.error().ToString();
  if (!tallies) return {};
  const testing::LogTally& t = tallies->front();
  std::printf(
      "%s raw log, %s local maps, validation half, every %d-th stretch: %d trials, right "
      "%.1f%%, confidently wrong %.1f%% (far %.1f%%), not localized or ambiguous %.1f%%\n",
      name.c_str(), local_map.c_str(), step, t.trials, 100.0 * t.right / std::max(1, t.trials),
      100.0 * t.wrong / std::max(1, t.trials), 100.0 * t.wrong_far / std::max(1, t.trials),
      100.0 * t.unsure() / std::max(1, t.trials));
  return t;
}

// A validation figure as measured (the same stretches as `floornav eval --suite full` without
// the sanitizers, every 10th or 5th under them): the right falling more than 3 points, or the
// confidently wrong (all, or far) rising more than 3 points, fails (two trials under the
// sanitizers).
struct RawLogExpectation {
  int trials;
  double right;
  double wrong;
  double wrong_far;  // of the wrong, those beyond LogTally::kFarM or kFarDeg
};

void ExpectRawLogFigure(const std::string& name, int step, const RawLogExpectation& e,
                        const std::string& local_map = "odometry") {
  const testing::LogTally t = RunRawValidation(name, step, local_map);
  ASSERT_EQ(t.trials, e.trials);
  EXPECT_GE(static_cast<double>(t.right) / t.trials, e.right - 0.03);
  EXPECT_LE(static_cast<double>(t.wrong) / t.trials, e.wrong + 0.03);
  EXPECT_LE(static_cast<double>(t.wrong_far) / t.trials, e.wrong_far + 0.03);
}

TEST(LocalizationLogTest, RawLogIntelValidationHalf) {
  FLOORNAV_REQUIRE_DATA("logs/raw/intel.frombag.log.gz");
  FLOORNAV_REQUIRE_DATA("logs/corrected/intel-corrected.log.gz");
  FLOORNAV_REQUIRE_DATA("maps/derived_intel/intel.yaml");
  if (Sanitized()) {
    ExpectRawLogFigure("intel", 10, {47, 11.0 / 47, 27.0 / 47, 6.0 / 47});
  } else {
    ExpectRawLogFigure("intel", 2, {232, 58.0 / 232, 105.0 / 232, 25.0 / 232});
  }
}

TEST(LocalizationLogTest, RawLogAcesValidationHalf) {
  FLOORNAV_REQUIRE_DATA("logs/raw/aces.frombag.log.gz");
  FLOORNAV_REQUIRE_DATA("logs/corrected/aces-corrected.log.gz");
  FLOORNAV_REQUIRE_DATA("maps/derived_aces/aces.yaml");
  if (Sanitized()) {
    ExpectRawLogFigure("aces", 5, {46, 14.0 / 46, 8.0 / 46, 3.0 / 46});
  } else {
    ExpectRawLogFigure("aces", 2, {113, 42.0 / 113, 8.0 / 113, 4.0 / 113});
  }
}

// The scan-matched local maps (StretchOptions::scan_match's defaults) on the study's stretches
// of kScanMatchedCorrectedScans: every second (every 10th / 5th under the sanitizers).
TEST(LocalizationLogTest, ScanMatchedLogIntelValidationHalf) {
  FLOORNAV_REQUIRE_DATA("logs/raw/intel.frombag.log.gz");
  FLOORNAV_REQUIRE_DATA("logs/corrected/intel-corrected.log.gz");
  FLOORNAV_REQUIRE_DATA("maps/derived_intel/intel.yaml");
  if (Sanitized()) {
    ExpectRawLogFigure("intel", 10, {46, 45.0 / 46, 0.0 / 46, 0.0 / 46}, "scan_matched");
  } else {
    ExpectRawLogFigure("intel", 2, {227, 223.0 / 227, 3.0 / 227, 0.0 / 227}, "scan_matched");
  }
}

TEST(LocalizationLogTest, ScanMatchedLogAcesValidationHalf) {
  FLOORNAV_REQUIRE_DATA("logs/raw/aces.frombag.log.gz");
  FLOORNAV_REQUIRE_DATA("logs/corrected/aces-corrected.log.gz");
  FLOORNAV_REQUIRE_DATA("maps/derived_aces/aces.yaml");
  if (Sanitized()) {
    ExpectRawLogFigure("aces", 5, {44, 35.0 / 44, 5.0 / 44, 1.0 / 44}, "scan_matched");
  } else {
    ExpectRawLogFigure("aces", 2, {109, 84.0 / 109, 14.0 / 109, 5.0 / 109}, "scan_matched");
  }
}

}  // namespace
}  // namespace floornav::localization
