// Test-only: the map-window study's trials (localization_window_study, the data tests). A
// window of 6-10 m is cut from a building map at a random pose and resolution, degraded (wall
// cells dropped, clutter added) and matched back; the outcome is right (within 0.15 m and
// 3 degrees and localized), confidently wrong (localized elsewhere) or unsure.
#pragma once

#include <random>

#include "floornav/core/geometry.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::localization::testing {

struct WindowTrialOptions {
  double min_size_m = 6.0;
  double max_size_m = 10.0;
  double drop_wall_fraction = 0.005;  // occupied cells turned unknown
  double clutter_fraction = 0.002;    // free cells turned occupied
  bool vary_resolution = true;        // local cells of 0.025, 0.05 or 0.1 m (ratio <= 4)
  int min_wall_cells = 40;            // windows with fewer occupied cells are redrawn
};

struct WindowTrial {
  Pose2 T_global_local;  // the truth
  mapping::OccupancyGrid local;
};

// A window centred on a free cell of `global` (redrawn until it holds min_wall_cells walls).
WindowTrial MakeWindowTrial(const mapping::OccupancyGrid& global, const WindowTrialOptions& o,
                            std::mt19937& rng);

// A square window of side size_m and cells of resolution_m at T_global_local: a local cell is
// occupied when any of 3x3 sample points of it falls on a global occupied cell, else free when
// any falls on a free one, else unknown.
mapping::OccupancyGrid CutWindowAt(const mapping::OccupancyGrid& global,
                                   const Pose2& T_global_local, double size_m, double resolution_m);

struct WindowOutcome {
  bool right = false;
  bool wrong = false;       // localized but not right
  bool best_right = false;  // the best candidate is right, whatever the status
  double error_m = 0, error_deg = 0;
};
WindowOutcome Classify(const LocalizationResult& r, const Pose2& truth);

}  // namespace floornav::localization::testing
