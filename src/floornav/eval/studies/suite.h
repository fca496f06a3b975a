// The `floornav eval` suite: every study on the splits it is asked for, its measurements paired
// into tune/validation rows, as JSON and as a Markdown table. Runs the studies only; the app
// writes the files.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/eval/run_config.h"
#include "floornav/eval/splits.h"
#include "floornav/eval/studies/measurement.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::eval::studies {

// Every study the suite knows, in the order it runs them.
inline constexpr const char* kStudyNames[] = {
    "vision", "planning", "calibration", "acceptance", "localization", "mission", "exploration"};

struct SuiteOptions {
  std::string data_dir;                // the shared data folder
  std::vector<std::string> splits;     // "tune" and/or "validation"
  bool quick = false;                  // the small subset run by the tests
  std::vector<std::string> studies;    // the studies to run (kStudyNames); empty: every one
  vision::SegmentationOptions vision;  // numeric parameters for the vision study
  RunConfig run;                       // the acceptance runs' module options
};

// A measurement and the split it was made on ("once" for data that is not split).
struct SplitMeasurement {
  std::string split;
  Measurement m;
};

struct SuiteResults {
  std::string suite;  // "quick" or "full"
  std::vector<std::string> splits;
  std::vector<SplitMeasurement> measurements;
  struct Skipped {
    std::string study;
    std::string reason;
  };
  std::vector<Skipped> skipped;
  struct Timing {
    std::string study;
    std::string split;
    double wall_s = 0.0;
  };
  std::vector<Timing> timings;
  // The commit each study was measured at, when it differs from the report's (MergeResults);
  // a study not listed was measured at Provenance::commit.
  std::map<std::string, std::string> measured_at;
};

// Errors: an unknown split or study name (kUsage), a study's own error naming the study.
Expected<SuiteResults> RunSuite(const SuiteOptions& options, const Splits& splits,
                                const ProgressFn& progress = {});

// Where the results came from, for the report's header.
struct Provenance {
  std::string commit;  // as given (empty: unknown)
  std::string splits_file;
  std::string data_dir;
};

// {"suite", "splits", "provenance", "studies": {name: {split: [measurements]}}, "rows",
// "skipped", "timings"}.
nlohmann::json ToJson(const SuiteResults& results, const Provenance& provenance);
// A Markdown document: provenance, then one table row per (study, metric, conditions) with the
// tune and validation values and item counts side by side, then the skipped studies.
std::string ToMarkdown(const SuiteResults& results, const Provenance& provenance);

// Results read back from ToJson's output, with their provenance. kParse naming the field when a
// member is missing or has the wrong type.
struct StoredResults {
  SuiteResults results;
  Provenance provenance;
};
Expected<StoredResults> FromJson(const nlohmann::json& json);

// `earlier` with the studies `fresh` ran replaced by fresh's (their measurements, timings and
// skips), measured at `fresh_commit`; the other studies keep theirs and the commit they were
// measured at. Rows are ordered by kStudyNames. kUsage when the suites or the splits differ (a
// table must not mix a quick study with full ones, or rows without their other split).
// kUsage unless a run of `suite` on `splits` may be merged into `earlier` (MergeResults).
Expected<void> CheckMergeable(const SuiteResults& earlier, const std::string& suite,
                              const std::vector<std::string>& splits);
Expected<StoredResults> MergeResults(const StoredResults& earlier, const SuiteResults& fresh,
                                     const std::string& fresh_commit);

}  // namespace floornav::eval::studies
