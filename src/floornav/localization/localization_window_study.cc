// One-off measurement (not a test; see docs/localization.md): windows cut from the building
// maps (testing/window_trials.h) matched back, per map and per split of eval/splits.yaml.
//
//   localization_window_study SPLITS.yaml DATA_DIR [windows=20] [seed=1] [maps=a,b,...]
//                             [csv=1] [localizer key=value ...]
//
// Prints, per map: right / confidently wrong / unsure, the best candidate right whatever the
// status, the median match time; then the totals per split. csv=1 adds one line per trial
// (map, trial, status, score, confidence, errors) for calibrating the decision thresholds.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "floornav/localization/map_matcher.h"
#include "floornav/localization/testing/window_trials.h"
#include "floornav/mapping/map_io.h"

namespace fl = floornav::localization;
namespace fs = std::filesystem;

namespace {

struct Setter {
  std::string key, value;
  bool found = false;
  void operator()(const char* name, double& v) {
    if (key == name) v = std::stod(value), found = true;
  }
  void operator()(const char* name, int& v) {
    if (key == name) v = std::stoi(value), found = true;
  }
  void operator()(const char* name, bool& v) {
    if (key == name) v = value == "1" || value == "true", found = true;
  }
  void operator()(const char* name, std::string& v) {
    if (key == name) v = value, found = true;
  }
};

struct Tally {
  int trials = 0, right = 0, wrong = 0, best_right = 0;
  std::vector<double> ms;
  void Add(const Tally& t) {
    trials += t.trials;
    right += t.right;
    wrong += t.wrong;
    best_right += t.best_right;
    ms.insert(ms.end(), t.ms.begin(), t.ms.end());
  }
};

void Print(const std::string& name, Tally t) {
  std::sort(t.ms.begin(), t.ms.end());
  const double n = std::max(1, t.trials);
  std::printf(
      "%-28s %4d  right %5.1f%%  wrong %4.1f%%  unsure %5.1f%%  best-right %5.1f%%  median %6.1f "
      "ms  max %6.1f ms\n",
      name.c_str(), t.trials, 100 * t.right / n, 100 * t.wrong / n,
      100 * (t.trials - t.right - t.wrong) / n, 100 * t.best_right / n,
      t.ms.empty() ? 0 : t.ms[t.ms.size() / 2], t.ms.empty() ? 0 : t.ms.back());
}

// The map file of a maps/<folder>: its first YAML by name.
std::string MapYaml(const fs::path& folder) {
  std::vector<std::string> yamls;
  for (const auto& e : fs::directory_iterator(folder))
    if (e.path().extension() == ".yaml") yamls.push_back(e.path().string());
  std::sort(yamls.begin(), yamls.end());
  return yamls.empty() ? std::string() : yamls.front();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(
        stderr,
        "usage: %s SPLITS.yaml DATA_DIR [windows=N] [seed=S] [maps=a,b] [csv=1] [key=value ...]\n",
        argv[0]);
    return 2;
  }
  const YAML::Node splits = YAML::LoadFile(argv[1]);
  const fs::path data = argv[2];
  int windows = 20, seed = 1;
  bool csv = false;
  std::vector<std::string> only;
  fl::LocalizerOptions options;
  for (int i = 3; i < argc; ++i) {
    const std::string a = argv[i];
    const auto eq = a.find('=');
    if (eq == std::string::npos) return std::fprintf(stderr, "bad argument %s\n", a.c_str()), 2;
    const std::string k = a.substr(0, eq), v = a.substr(eq + 1);
    if (k == "windows") {
      windows = std::stoi(v);
    } else if (k == "seed") {
      seed = std::stoi(v);
    } else if (k == "csv") {
      csv = v == "1";
    } else if (k == "maps") {
      for (std::size_t p = 0; p <= v.size();) {
        const auto c = std::min(v.find(',', p), v.size());
        only.push_back(v.substr(p, c - p));
        p = c + 1;
      }
    } else {
      Setter s{k, v};
      fl::VisitFields(options, s);
      if (!s.found) return std::fprintf(stderr, "unknown option %s\n", k.c_str()), 2;
    }
  }
  if (auto ok = fl::Validate(options); !ok)
    return std::fprintf(stderr, "%s\n", ok.error().message.c_str()), 2;
  std::map<std::string, Tally> per_split;
  for (const char* split : {"tune", "validation"}) {
    int map_index = 0;
    for (const auto& node : splits["maps"][split]) {
      const std::string name = node.as<std::string>();
      ++map_index;
      if (!only.empty() && std::find(only.begin(), only.end(), name) == only.end()) continue;
      auto global = floornav::mapping::LoadRosMap(MapYaml(data / "maps" / name));
      if (!global) {
        std::fprintf(stderr, "%s: %s\n", name.c_str(), global.error().ToString().c_str());
        continue;
      }
      const fl::MapMatcher matcher(*global, options);
      matcher.Precompute();
      std::mt19937 rng(static_cast<unsigned>(seed * 7919 + map_index * 104729 + (split[0] == 'v')));
      Tally t;
      for (int w = 0; w < windows; ++w) {
        const auto trial = fl::testing::MakeWindowTrial(*global, {}, rng);
        const auto t0 = std::chrono::steady_clock::now();
        auto r = matcher.Match(trial.local);
        t.ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
        if (!r) {
          std::fprintf(stderr, "%s: %s\n", name.c_str(), r.error().ToString().c_str());
          continue;
        }
        const auto out = fl::testing::Classify(*r, trial.T_global_local);
        ++t.trials;
        t.right += out.right;
        t.wrong += out.wrong;
        t.best_right += out.best_right;
        if (csv) {
          const double second = r->candidates.size() > 1 ? r->candidates[1].score : 0.0;
          std::printf("csv,%s,%s,%d,%s,%.4f,%.4f,%.4f,%d,%.3f,%.2f,%.3f\n", split, name.c_str(), w,
                      fl::ToString(r->status), r->score, second, r->confidence, out.best_right,
                      out.error_m, out.error_deg, trial.local.resolution_m());
        }
      }
      Print(std::string(split) + " " + name, t);
      per_split[split].Add(t);
      std::fflush(stdout);
    }
  }
  for (const auto& [split, t] : per_split) Print(std::string("ALL ") + split, t);
  return 0;
}
