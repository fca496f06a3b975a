#include "floornav/eval/studies/suite.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <tuple>

#include "floornav/eval/studies/acceptance_study.h"
#include "floornav/eval/studies/calibration_study.h"
#include "floornav/eval/studies/exploration_study.h"
#include "floornav/eval/studies/localization_study.h"
#include "floornav/eval/studies/log_localization_study.h"
#include "floornav/eval/studies/mission_study.h"
#include "floornav/eval/studies/planning_study.h"
#include "floornav/eval/studies/sim_calibration_study.h"
#include "floornav/eval/studies/sim_vision_study.h"
#include "floornav/eval/studies/vision_study.h"

namespace floornav::eval::studies {
namespace {

// The quick suite's subset: a few planning queries per map, a few photos per calibration set,
// one world with two goals per split. The vision study is fast enough to run whole.
constexpr int kQuickQueriesPerMap = 5;
// The navigator's simulated frames per world: the quick suite's few, the full study's.
constexpr int kQuickSimVisionFrames = 5;
constexpr int kFullSimVisionFrames = 100;
constexpr int kQuickCalibrationImages = 3;
// Simulated calibrations per world (one per seed of the simulator's noise).
constexpr int kQuickSimCalibrationSeeds = 2;
constexpr int kFullSimCalibrationSeeds = 10;
constexpr int kQuickAcceptanceGoals = 2;
constexpr int kFullAcceptanceGoals = 20;
// Map windows per map: the quick suite's slice (totals only) and the full study.
constexpr int kQuickLocalizationWindows = 2;
constexpr int kFullLocalizationWindows = 20;
// Missions per world: the full suite's seeds (each with both kidnapping spots); the quick suite
// runs one mission with the demo's spot in the office (the cheapest world) on the split's first
// seed.
constexpr int kFullMissionSeeds = 5;
// Stretches of the real logs per log: the quick suite's few, and the full study's step between
// stretch starts (in corrected scans).
constexpr int kQuickLogStretches = 4;
constexpr int kFullLogStretchStep = 2;
// The quick suite explores the split's first world for this share of its time limit.
constexpr double kQuickExplorationLimitScale = 0.05;

// The study a run belongs to: its name up to a parenthesis ("acceptance (continuous)" is
// "acceptance").
std::string StudyOf(const std::string& run_name) { return run_name.substr(0, run_name.find(" (")); }

class Runner {
 public:
  Runner(const ProgressFn& progress, const std::vector<std::string>& selected, SuiteResults& r)
      : progress_(progress), selected_(selected), results_(r) {}

  // Runs `study` and files its measurements under `split`, timing it; nothing when its study
  // (StudyOf) is not selected.
  template <class Fn>
  Expected<void> Run(const std::string& study, const std::string& split, Fn fn) {
    const std::string name = StudyOf(study);
    if (!selected_.empty() &&
        std::find(selected_.begin(), selected_.end(), name) == selected_.end()) {
      return {};
    }
    if (progress_) progress_(fmt::format("[{}] {} ...", split, study));
    const auto start = std::chrono::steady_clock::now();
    Expected<std::vector<Measurement>> ms = fn();
    if (!ms) return tl::unexpected(Annotate(ms.error(), study + " study on " + split));
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    for (auto& m : *ms) results_.measurements.push_back({split, std::move(m)});
    results_.timings.push_back({study, split, s});
    if (progress_) progress_(fmt::format("[{}] {} done in {:.1f} s", split, study, s));
    return {};
  }

 private:
  const ProgressFn& progress_;
  const std::vector<std::string>& selected_;
  SuiteResults& results_;
};

}  // namespace

Expected<SuiteResults> RunSuite(const SuiteOptions& o, const Splits& splits,
                                const ProgressFn& progress) {
  SuiteResults results;
  results.suite = o.quick ? "quick" : "full";
  results.splits = o.splits;
  for (const auto& split : o.splits) {
    if (split != "tune" && split != "validation") {
      return MakeError(ErrorCode::kUsage, "unknown split '{}' (tune or validation)", split);
    }
  }
  for (const auto& study : o.studies) {
    if (std::find(std::begin(kStudyNames), std::end(kStudyNames), study) == std::end(kStudyNames))
      return MakeError(ErrorCode::kUsage, "unknown study '{}' (one of {})", study,
                       fmt::join(kStudyNames, ", "));
  }
  Runner runner(progress, o.studies, results);
  // The split's worlds; the quick suite's runs take its first only.
  const auto worlds_of = [&](const std::string& split) {
    const auto& worlds = splits.worlds.Get(split);
    return o.quick && !worlds.empty() ? std::vector<std::string>{worlds.front()} : worlds;
  };
  for (const auto& split : o.splits) {
    auto ran_vision = runner.Run("vision", split, [&] {
      return RunVisionStudy({o.data_dir, splits.hospital_floor.Get(split), {}, o.vision}, progress);
    });
    if (!ran_vision) return tl::unexpected(ran_vision.error());
    auto ran_sim_vision = runner.Run("vision (simulator)", split, [&] {
      SimVisionStudyInputs in;
      in.data_dir = o.data_dir;
      in.worlds = worlds_of(split);
      in.seed = splits.Seeds(split).first;
      in.frames_per_world = o.quick ? kQuickSimVisionFrames : kFullSimVisionFrames;
      in.base = o.vision;
      return RunSimVisionStudy(in, o.run, progress);
    });
    if (!ran_sim_vision) return tl::unexpected(ran_sim_vision.error());
    auto ran_planning = runner.Run("planning", split, [&] {
      return RunPlanningStudy(
          {o.data_dir, splits.moving_ai.Get(split), o.quick ? kQuickQueriesPerMap : 0}, progress);
    });
    if (!ran_planning) return tl::unexpected(ran_planning.error());
  }
  auto ran_calibration = runner.Run("calibration", "once", [&] {
    return RunCalibrationStudy({o.data_dir, o.quick ? kQuickCalibrationImages : 0}, progress);
  });
  if (!ran_calibration) return tl::unexpected(ran_calibration.error());
  for (const auto& split : o.splits) {
    auto ran_sim_calibration = runner.Run("calibration (simulator)", split, [&] {
      SimCalibrationStudyInputs in;
      in.data_dir = o.data_dir;
      in.worlds = worlds_of(split);
      in.first_seed = splits.Seeds(split).first;
      in.seeds = o.quick ? kQuickSimCalibrationSeeds : kFullSimCalibrationSeeds;
      return RunSimCalibrationStudy(in, o.run, progress);
    });
    if (!ran_sim_calibration) return tl::unexpected(ran_sim_calibration.error());
  }
  for (const auto& split : o.splits) {
    auto ran_acceptance = runner.Run("acceptance", split, [&] {
      AcceptanceStudyInputs in;
      in.data_dir = o.data_dir;
      in.worlds = worlds_of(split);
      in.goals_per_world = o.quick ? kQuickAcceptanceGoals : kFullAcceptanceGoals;
      in.seed = splits.Seeds(split).first;
      return RunAcceptanceStudy(in, o.run, progress);
    });
    if (!ran_acceptance) return tl::unexpected(ran_acceptance.error());
    if (o.quick) continue;  // the continuous run is the full suite's only
    auto ran_continuous = runner.Run("acceptance (continuous)", split, [&] {
      AcceptanceStudyInputs in;
      in.data_dir = o.data_dir;
      in.worlds = splits.worlds.Get(split);
      in.goals_per_world = kFullAcceptanceGoals;
      in.seed = splits.Seeds(split).first;
      in.continuous = true;
      return RunAcceptanceStudy(in, o.run, progress);
    });
    if (!ran_continuous) return tl::unexpected(ran_continuous.error());
  }
  for (const auto& split : o.splits) {
    auto ran_localization = runner.Run("localization", split, [&] {
      LocalizationStudyInputs in;
      in.data_dir = o.data_dir;
      in.maps = splits.maps.Get(split);
      in.profiles = {"paper", "likelihood"};
      in.windows_per_map = o.quick ? kQuickLocalizationWindows : kFullLocalizationWindows;
      in.per_map = !o.quick;
      in.validation = split == "validation";
      return RunLocalizationStudy(in, progress);
    });
    if (!ran_localization) return tl::unexpected(ran_localization.error());
    auto ran_logs = runner.Run("localization (logs)", split, [&] {
      LogLocalizationStudyInputs in;
      in.data_dir = o.data_dir;
      for (const auto& [log, halves] : splits.logs) {
        for (const auto& half : halves.Get(split)) in.logs.push_back({log, half});
      }
      in.profiles = {"paper", "likelihood"};
      in.step = o.quick ? 1 : kFullLogStretchStep;
      in.max_stretches = o.quick ? kQuickLogStretches : 0;
      return RunLogLocalizationStudy(in, progress);
    });
    if (!ran_logs) return tl::unexpected(ran_logs.error());
  }
  for (const auto& split : o.splits) {
    auto ran_mission = runner.Run("mission", split, [&] {
      const auto& worlds = splits.worlds.Get(split);
      MissionStudyInputs in;
      in.data_dir = o.data_dir;
      in.worlds = o.quick ? std::vector<std::string>{"office"} : worlds;
      in.first_seed = splits.Seeds(split).first;
      in.seeds = o.quick ? 1 : kFullMissionSeeds;
      if (o.quick) in.kidnap_spots = {"known"};
      return RunMissionStudy(in, o.run, progress);
    });
    if (!ran_mission) return tl::unexpected(ran_mission.error());
  }
  for (const auto& split : o.splits) {
    auto ran_exploration = runner.Run("exploration", split, [&] {
      ExplorationStudyInputs in;
      in.data_dir = o.data_dir;
      in.worlds = worlds_of(split);
      in.seed = splits.Seeds(split).first;
      in.limit_scale = o.quick ? kQuickExplorationLimitScale : 1.0;
      return RunExplorationStudy(in, o.run, progress);
    });
    if (!ran_exploration) return tl::unexpected(ran_exploration.error());
  }
  return results;
}

namespace {

nlohmann::json ToJson(const Measurement& m) {
  return {
      {"metric", m.metric}, {"conditions", m.conditions}, {"value", m.value}, {"items", m.items}};
}

// One table row: a (study, metric, conditions) with its value on each split.
struct Row {
  std::string study, metric, conditions;
  std::map<std::string, const Measurement*> by_split;
};

std::vector<Row> Rows(const SuiteResults& r) {
  std::vector<Row> rows;
  std::map<std::tuple<std::string, std::string, std::string>, std::size_t> index;
  for (const auto& sm : r.measurements) {
    const auto key = std::make_tuple(sm.m.study, sm.m.metric, sm.m.conditions);
    auto it = index.find(key);
    if (it == index.end()) {
      it = index.emplace(key, rows.size()).first;
      rows.push_back({sm.m.study, sm.m.metric, sm.m.conditions, {}});
    }
    rows[it->second].by_split[sm.split] = &sm.m;
  }
  return rows;
}

const Measurement* Find(const Row& row, const std::string& split) {
  auto it = row.by_split.find(split);
  return it == row.by_split.end() ? nullptr : it->second;
}

}  // namespace

nlohmann::json ToJson(const SuiteResults& r, const Provenance& p) {
  nlohmann::json j;
  j["suite"] = r.suite;
  j["splits"] = r.splits;
  j["provenance"] = {
      {"commit", p.commit}, {"splits_file", p.splits_file}, {"data_dir", p.data_dir}};
  if (!r.measured_at.empty()) j["provenance"]["study_commits"] = r.measured_at;
  j["studies"] = nlohmann::json::object();
  for (const auto& sm : r.measurements) j["studies"][sm.m.study][sm.split].push_back(ToJson(sm.m));
  j["rows"] = nlohmann::json::array();
  for (const auto& row : Rows(r)) {
    nlohmann::json e{{"study", row.study}, {"metric", row.metric}, {"conditions", row.conditions}};
    for (const auto& [split, m] : row.by_split)
      e[split] = {{"value", m->value}, {"items", m->items}};
    j["rows"].push_back(e);
  }
  j["skipped"] = nlohmann::json::array();
  for (const auto& s : r.skipped) {
    j["skipped"].push_back({{"study", s.study}, {"reason", s.reason}});
    j["studies"][s.study] = {{"skipped", s.reason}};
  }
  j["timings"] = nlohmann::json::array();
  for (const auto& t : r.timings) {
    j["timings"].push_back({{"study", t.study}, {"split", t.split}, {"wall_s", t.wall_s}});
  }
  return j;
}

namespace {

// "`abc1234`", or "`abc1234` (mission: `def5678`)" when studies were merged in from other builds.
std::string CommitText(const SuiteResults& r, const Provenance& p) {
  std::string text = fmt::format("`{}`", p.commit.empty() ? "unknown" : p.commit);
  std::string others;
  for (const auto& [study, commit] : r.measured_at) {
    if (commit == p.commit) continue;
    others += fmt::format("{}{}: `{}`", others.empty() ? "" : ", ", study, commit);
  }
  return others.empty() ? text : fmt::format("{} ({})", text, others);
}

}  // namespace

std::string ToMarkdown(const SuiteResults& r, const Provenance& p) {
  std::string out = "# floornav evaluation results\n\n";
  out += fmt::format(
      "Generated by `floornav eval --suite {}` from commit {}, splits `{}`, data `{}`. "
      "Figures on `validation` were never used to choose a parameter; `tune` is beside them.\n\n",
      r.suite, CommitText(r, p), p.splits_file, p.data_dir);
  out +=
      "Each study's section lists first the figures measured on both splits (or on unsplit "
      "data), the ones to compare, then those of single worlds or maps, which belong to one "
      "split.\n";
  auto value = [](const Measurement* m) { return m ? fmt::format("{:.4g}", m->value) : "-"; };
  auto items = [](const Measurement* m) { return m ? fmt::format("{}", m->items) : "-"; };
  auto line = [&](const Row& row) {
    if (const Measurement* once = Find(row, "once")) {
      return fmt::format("| {} | {} | {} | {:.4g} (not split) | {:.4g} (not split) | {} |\n",
                         row.study, row.metric, row.conditions, once->value, once->value,
                         once->items);
    }
    const Measurement* t = Find(row, "tune");
    const Measurement* v = Find(row, "validation");
    return fmt::format("| {} | {} | {} | {} | {} | {} / {} |\n", row.study, row.metric,
                       row.conditions, value(t), value(v), items(t), items(v));
  };
  const std::vector<Row> rows = Rows(r);
  std::vector<std::string> studies;  // in the order they first appear
  for (const auto& row : rows)
    if (std::find(studies.begin(), studies.end(), row.study) == studies.end())
      studies.push_back(row.study);
  for (const auto& study : studies) {
    out += fmt::format("\n## {}\n\n", study);
    out += "| study | metric | conditions | tune | validation | items (tune / validation) |\n";
    out += "|---|---|---|---|---|---|\n";
    for (const bool paired : {true, false}) {
      for (const auto& row : rows) {
        if (row.study != study) continue;
        const bool both = Find(row, "once") || (Find(row, "tune") && Find(row, "validation"));
        if (both == paired) out += line(row);
      }
    }
  }
  if (!r.skipped.empty()) {
    out += "\nNot run:\n\n";
    for (const auto& s : r.skipped) out += fmt::format("- {}: {}\n", s.study, s.reason);
  }
  out += "\nWall time per study:\n\n";
  for (const auto& t : r.timings) {
    out += fmt::format("- {} ({}): {:.1f} s\n", t.study, t.split, t.wall_s);
  }
  return out;
}

Expected<StoredResults> FromJson(const nlohmann::json& j) {
  StoredResults stored;
  SuiteResults& r = stored.results;
  try {
    r.suite = j.at("suite").get<std::string>();
    r.splits = j.at("splits").get<std::vector<std::string>>();
    const auto& p = j.at("provenance");
    stored.provenance = {p.at("commit").get<std::string>(), p.at("splits_file").get<std::string>(),
                         p.at("data_dir").get<std::string>()};
    if (p.contains("study_commits"))
      r.measured_at = p.at("study_commits").get<std::map<std::string, std::string>>();
    for (const auto& row : j.at("rows")) {
      for (const char* split : {"tune", "validation", "once"}) {
        if (!row.contains(split)) continue;
        const auto& v = row.at(split);
        r.measurements.push_back(
            {split,
             {row.at("study").get<std::string>(), row.at("metric").get<std::string>(),
              row.at("conditions").get<std::string>(), v.at("value").get<double>(),
              v.at("items").get<int>()}});
      }
    }
    for (const auto& s : j.at("skipped"))
      r.skipped.push_back({s.at("study").get<std::string>(), s.at("reason").get<std::string>()});
    for (const auto& t : j.at("timings")) {
      r.timings.push_back({t.at("study").get<std::string>(), t.at("split").get<std::string>(),
                           t.at("wall_s").get<double>()});
    }
  } catch (const nlohmann::json::exception& e) {
    return MakeError(ErrorCode::kParse, "results: {}", e.what());
  }
  return stored;
}

Expected<void> CheckMergeable(const SuiteResults& earlier, const std::string& suite,
                              const std::vector<std::string>& splits) {
  if (earlier.suite != suite)
    return MakeError(ErrorCode::kUsage, "cannot merge a {} suite's studies into a {} suite's table",
                     suite, earlier.suite);
  if (earlier.splits != splits)
    return MakeError(ErrorCode::kUsage, "cannot merge studies run on {} into a table of {}",
                     fmt::join(splits, " and "), fmt::join(earlier.splits, " and "));
  return {};
}

Expected<StoredResults> MergeResults(const StoredResults& earlier, const SuiteResults& fresh,
                                     const std::string& fresh_commit) {
  const SuiteResults& old = earlier.results;
  if (auto ok = CheckMergeable(old, fresh.suite, fresh.splits); !ok)
    return tl::unexpected(ok.error());
  std::vector<std::string> rerun;  // the studies fresh ran
  for (const auto& t : fresh.timings) rerun.push_back(StudyOf(t.study));
  for (const auto& s : fresh.skipped) rerun.push_back(s.study);
  const auto was_rerun = [&](const std::string& study) {
    return std::find(rerun.begin(), rerun.end(), study) != rerun.end();
  };
  StoredResults merged{old, earlier.provenance};
  SuiteResults& r = merged.results;
  // Every study's commit written out, so that the report's own commit can become the fresh one.
  for (const auto& t : old.timings)
    r.measured_at.try_emplace(StudyOf(t.study), earlier.provenance.commit);
  const auto keep_old = [&](const auto& items, auto study_of) {
    std::decay_t<decltype(items)> kept;
    for (const auto& item : items)
      if (!was_rerun(study_of(item))) kept.push_back(item);
    return kept;
  };
  r.measurements = keep_old(old.measurements, [](const SplitMeasurement& m) { return m.m.study; });
  r.timings = keep_old(old.timings, [](const SuiteResults::Timing& t) { return StudyOf(t.study); });
  r.skipped = keep_old(old.skipped, [](const SuiteResults::Skipped& s) { return s.study; });
  r.measurements.insert(r.measurements.end(), fresh.measurements.begin(), fresh.measurements.end());
  r.timings.insert(r.timings.end(), fresh.timings.begin(), fresh.timings.end());
  r.skipped.insert(r.skipped.end(), fresh.skipped.begin(), fresh.skipped.end());
  for (const auto& study : rerun) r.measured_at[study] = fresh_commit;
  const auto rank = [](const std::string& study) {
    return std::find(std::begin(kStudyNames), std::end(kStudyNames), StudyOf(study)) -
           std::begin(kStudyNames);
  };
  std::stable_sort(r.measurements.begin(), r.measurements.end(),
                   [&](const SplitMeasurement& a, const SplitMeasurement& b) {
                     return rank(a.m.study) < rank(b.m.study);
                   });
  std::stable_sort(r.timings.begin(), r.timings.end(),
                   [&](const SuiteResults::Timing& a, const SuiteResults::Timing& b) {
                     return rank(a.study) < rank(b.study);
                   });
  merged.provenance.commit = fresh_commit;
  return merged;
}

}  // namespace floornav::eval::studies
