// Global localization on map windows: windows of 6-10 m cut from the building maps at a random
// free cell, rotation and cell size, degraded and matched back (localization/testing/
// window_trials.h), per localization profile. Per map (optionally) and over all maps: the fraction
// right (localized within 0.15 m and 3 degrees), confidently wrong (localized elsewhere), and whose
// best candidate is right whatever the status.
#pragma once

#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/eval/studies/measurement.h"
#include "floornav/localization/map_matcher.h"

namespace floornav::eval::studies {

struct LocalizationStudyInputs {
  std::string data_dir;               // the shared data folder
  std::vector<std::string> maps;      // folders under maps/ (each matched with its first YAML)
  std::vector<std::string> profiles;  // localization profiles ("paper", "likelihood")
  int windows_per_map = 20;
  // The windows of a map are drawn from a generator seeded by the seed, the map's place in
  // `maps` (1-based) and the split, as localization_window_study does: the same seed, maps and
  // split give the same windows as that tool, and every profile sees the same windows.
  int seed = 1;
  bool validation = false;
  bool per_map = true;  // false: the totals over all maps only
};

// The localizer's options of each named profile, everything else at its default; the error of
// the first profile Validate refuses.
Expected<std::vector<localization::LocalizerOptions>> ProfileOptions(
    const std::vector<std::string>& profiles);

// Errors: a map folder without a readable map, an unknown profile.
Expected<std::vector<Measurement>> RunLocalizationStudy(const LocalizationStudyInputs& inputs,
                                                        const ProgressFn& progress = {});

}  // namespace floornav::eval::studies
