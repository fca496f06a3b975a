// Global localization on the real laser logs (Intel, ACES): local maps drawn from stretches of
// the RAW log (localization/testing/log_trials.h), each scan placed by the log's own odometry
// or by incremental scan matching with that odometry as the prior, matched against the map
// built from the SLAM-corrected log (maps/derived_<log>/<log>.yaml), on the half of each log
// the split names. Per log and localization profile: the fraction of stretches right (localized
// within 0.15 m and 3 degrees), confidently wrong (localized elsewhere; and of those, how many
// by over 0.5 m or 10 degrees), not localized or ambiguous, and the median position error of
// the localized ones (0 over 0 items when none is). The measurements are filed under study
// "localization", metrics "log stretches ...".
#pragma once

#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/eval/studies/measurement.h"
#include "floornav/localization/testing/log_trials.h"

namespace floornav::eval::studies {

// One log and the half of it to run on.
struct LogHalfInput {
  // "intel", "aces": logs/raw/<log>.frombag.log.gz, logs/corrected/<log>-corrected.log.gz and
  // maps/derived_<log>/<log>.yaml under the data folder.
  std::string log;
  std::string half;  // "first_half" or "second_half" (the splits file's names)
};

struct LogLocalizationStudyInputs {
  std::string data_dir;               // the shared data folder
  std::vector<LogHalfInput> logs;     // in the order reported
  std::vector<std::string> profiles;  // localization profiles ("paper", "likelihood")
  // Its local_map is ignored: every kind of local_maps is run in turn.
  localization::testing::StretchOptions stretch;
  // StretchOptions::local_map kinds, in the order reported.
  std::vector<std::string> local_maps = {"odometry", "scan_matched"};
  // The scan-matched kind's stretch length (its StretchOptions::corrected_scans; the odometry
  // kind takes stretch's).
  int scan_matched_corrected_scans = localization::testing::kScanMatchedCorrectedScans;
  int step = 1;           // every step-th stretch of the half (starts are corrected scans)
  int max_stretches = 0;  // > 0: at most this many of those, spread evenly over the half
};

// Errors: a log or map that cannot be read, logs that do not pair up, an unknown half, kind of
// local map or profile.
Expected<std::vector<Measurement>> RunLogLocalizationStudy(const LogLocalizationStudyInputs& inputs,
                                                           const ProgressFn& progress = {});

}  // namespace floornav::eval::studies
