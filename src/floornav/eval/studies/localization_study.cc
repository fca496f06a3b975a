#include "floornav/eval/studies/localization_study.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <random>

#include "floornav/localization/map_matcher.h"
#include "floornav/localization/testing/window_trials.h"
#include "floornav/mapping/map_io.h"

namespace floornav::eval::studies {
namespace {

namespace fs = std::filesystem;
namespace loc = localization;

struct Tally {
  int trials = 0;
  int right = 0;
  int wrong = 0;
  int best_right = 0;

  void Add(const Tally& o) {
    trials += o.trials;
    right += o.right;
    wrong += o.wrong;
    best_right += o.best_right;
  }
};

void Emit(const std::string& conditions, const Tally& t, std::vector<Measurement>& out) {
  const double n = std::max(1, t.trials);
  out.push_back({"localization", "windows right", conditions, t.right / n, t.trials});
  out.push_back({"localization", "windows confidently wrong", conditions, t.wrong / n, t.trials});
  out.push_back({"localization", "best candidate right", conditions, t.best_right / n, t.trials});
}

// The map file of a maps/<folder>: its first YAML by name.
Expected<std::string> MapYaml(const fs::path& folder) {
  std::error_code ec;
  std::vector<std::string> yamls;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    if (e.path().extension() == ".yaml") yamls.push_back(e.path().string());
  }
  if (ec)
    return MakeError(ErrorCode::kNotFound, "cannot list {}: {}", folder.string(), ec.message());
  if (yamls.empty()) return MakeError(ErrorCode::kNotFound, "no map YAML in {}", folder.string());
  return *std::min_element(yamls.begin(), yamls.end());
}

// `windows` windows of `global`, each matched by every matcher; one tally per matcher.
Expected<std::vector<Tally>> RunWindows(const mapping::OccupancyGrid& global,
                                        const std::vector<loc::MapMatcher>& matchers, int windows,
                                        unsigned seed) {
  std::vector<Tally> tallies(matchers.size());
  std::mt19937 rng(seed);
  for (int w = 0; w < windows; ++w) {
    const auto trial = loc::testing::MakeWindowTrial(global, {}, rng);
    for (std::size_t p = 0; p < matchers.size(); ++p) {
      auto r = matchers[p].Match(trial.local);
      if (!r) return tl::unexpected(Annotate(r.error(), fmt::format("window {}", w)));
      const auto outcome = loc::testing::Classify(*r, trial.T_global_local);
      Tally& t = tallies[p];
      ++t.trials;
      t.right += outcome.right;
      t.wrong += outcome.wrong;
      t.best_right += outcome.best_right;
    }
  }
  return tallies;
}

}  // namespace

Expected<std::vector<loc::LocalizerOptions>> ProfileOptions(
    const std::vector<std::string>& profiles) {
  std::vector<loc::LocalizerOptions> options;
  for (const auto& profile : profiles) {
    loc::LocalizerOptions o;
    o.profile = profile;
    if (auto ok = loc::Validate(o); !ok) return tl::unexpected(ok.error());
    options.push_back(o);
  }
  return options;
}

Expected<std::vector<Measurement>> RunLocalizationStudy(const LocalizationStudyInputs& in,
                                                        const ProgressFn& progress) {
  auto profile_options = ProfileOptions(in.profiles);
  if (!profile_options) return tl::unexpected(profile_options.error());
  const std::vector<loc::LocalizerOptions>& options = *profile_options;
  std::vector<Measurement> out;
  std::vector<Tally> all(in.profiles.size());
  for (std::size_t m = 0; m < in.maps.size(); ++m) {
    const std::string& name = in.maps[m];
    if (progress) progress("localization: " + name);
    auto yaml = MapYaml(fs::path(in.data_dir) / "maps" / name);
    if (!yaml) return tl::unexpected(yaml.error());
    auto global = mapping::LoadRosMap(*yaml);
    if (!global) return tl::unexpected(Annotate(global.error(), name));
    std::vector<loc::MapMatcher> matchers;
    for (const auto& o : options) {
      matchers.emplace_back(*global, o);
      matchers.back().Precompute();
    }
    const unsigned seed = static_cast<unsigned>(in.seed * 7919 + static_cast<int>(m + 1) * 104729 +
                                                (in.validation ? 1 : 0));
    auto tallies = RunWindows(*global, matchers, in.windows_per_map, seed);
    if (!tallies) return tl::unexpected(Annotate(tallies.error(), name));
    for (std::size_t p = 0; p < in.profiles.size(); ++p) {
      if (in.per_map) Emit(fmt::format("profile {}, {}", in.profiles[p], name), (*tallies)[p], out);
      all[p].Add((*tallies)[p]);
    }
  }
  for (std::size_t p = 0; p < in.profiles.size(); ++p) {
    Emit(fmt::format("profile {}, all maps", in.profiles[p]), all[p], out);
  }
  return out;
}

}  // namespace floornav::eval::studies
