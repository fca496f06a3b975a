#include "floornav/eval/studies/log_localization_study.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "floornav/eval/studies/localization_study.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/mapping/map_io.h"

namespace floornav::eval::studies {
namespace {

namespace fs = std::filesystem;
namespace loc = localization;

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void Emit(const std::string& conditions, const loc::testing::LogTally& t,
          std::vector<Measurement>& out) {
  const double n = std::max(1, t.trials);
  out.push_back({"localization", "log stretches right", conditions, t.right / n, t.trials});
  out.push_back(
      {"localization", "log stretches confidently wrong", conditions, t.wrong / n, t.trials});
  out.push_back({"localization",
                 fmt::format("log stretches confidently wrong by over {} m or {} deg",
                             loc::testing::LogTally::kFarM, loc::testing::LogTally::kFarDeg),
                 conditions, t.wrong_far / n, t.trials});
  out.push_back({"localization", "log stretches not localized or ambiguous", conditions,
                 t.unsure() / n, t.trials});
  out.push_back({"localization", "log stretches median error of the localized (m)", conditions,
                 Median(t.localized_errors_m), static_cast<int>(t.localized_errors_m.size())});
}

// The conditions' words for a kind of local map.
std::string LocalMapWords(const std::string& kind) {
  return kind == "odometry" ? "raw odometry local maps"
                            : "scan-matched local maps from the raw log";
}

}  // namespace

Expected<std::vector<Measurement>> RunLogLocalizationStudy(const LogLocalizationStudyInputs& in,
                                                           const ProgressFn& progress) {
  auto profile_options = ProfileOptions(in.profiles);
  if (!profile_options) return tl::unexpected(profile_options.error());
  const std::vector<loc::LocalizerOptions>& options = *profile_options;
  for (const auto& kind : in.local_maps) {
    auto parsed = loc::testing::ParseLocalMapKind(kind);
    if (!parsed) return tl::unexpected(parsed.error());
  }
  std::vector<Measurement> out;
  const fs::path data(in.data_dir);
  for (const auto& item : in.logs) {
    auto half = loc::testing::ParseLogHalf(item.half);
    if (!half) return tl::unexpected(Annotate(half.error(), item.log));
    if (progress) progress(fmt::format("localization (logs): {}, {}", item.log, item.half));
    auto log = loc::testing::LoadPairedLog(
        (data / "logs" / "raw" / (item.log + ".frombag.log.gz")).string(),
        (data / "logs" / "corrected" / (item.log + "-corrected.log.gz")).string());
    if (!log) return tl::unexpected(log.error());
    const fs::path map_path = data / "maps" / ("derived_" + item.log) / (item.log + ".yaml");
    auto global = mapping::LoadRosMap(map_path.string());
    if (!global) return tl::unexpected(Annotate(global.error(), item.log));
    std::vector<loc::MapMatcher> matchers;
    for (const auto& o : options) matchers.emplace_back(*global, o);
    std::vector<const loc::MapMatcher*> matcher_ptrs;
    for (const auto& m : matchers) {
      m.Precompute();
      matcher_ptrs.push_back(&m);
    }
    for (const auto& kind : in.local_maps) {
      loc::testing::StretchOptions stretch = in.stretch;
      stretch.local_map = kind;
      if (kind == "scan_matched") stretch.corrected_scans = in.scan_matched_corrected_scans;
      const auto starts = loc::testing::SelectStretches(
          loc::testing::StretchStarts(*log, stretch, *half), in.step, in.max_stretches);
      auto tallies = loc::testing::RunRawLogTrials(*log, starts, stretch, matcher_ptrs);
      if (!tallies) return tl::unexpected(Annotate(tallies.error(), item.log));
      for (std::size_t p = 0; p < in.profiles.size(); ++p) {
        Emit(fmt::format("{}, {}, corrected-log map, stretches of {} corrected scans, profile {}",
                         item.log, LocalMapWords(kind), stretch.corrected_scans, in.profiles[p]),
             (*tallies)[p], out);
      }
    }
  }
  return out;
}

}  // namespace floornav::eval::studies
