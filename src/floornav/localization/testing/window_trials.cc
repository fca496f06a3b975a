#include "floornav/localization/testing/window_trials.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace floornav::localization::testing {

using mapping::CellState;
using mapping::OccupancyGrid;

OccupancyGrid CutWindowAt(const OccupancyGrid& global, const Pose2& T, double size_m,
                          double resolution_m) {
  mapping::GridGeometry g;
  g.resolution_m = resolution_m;
  g.width = g.height = static_cast<int>(std::round(size_m / resolution_m));
  g.origin = {-0.5 * g.width * resolution_m, -0.5 * g.height * resolution_m};
  OccupancyGrid local(g);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const Point2 c = g.CellCenter({x, y});
      bool occupied = false, free = false;
      for (int j = -1; j <= 1; ++j) {
        for (int i = -1; i <= 1; ++i) {
          const CellState s =
              global.StateAt(T * Point2{c.x + i * resolution_m / 3, c.y + j * resolution_m / 3});
          occupied |= s == CellState::kOccupied;
          free |= s == CellState::kFree;
        }
      }
      local.set(x, y,
                occupied ? CellState::kOccupied : (free ? CellState::kFree : CellState::kUnknown));
    }
  }
  return local;
}

WindowTrial MakeWindowTrial(const OccupancyGrid& global, const WindowTrialOptions& o,
                            std::mt19937& rng) {
  std::vector<int> free_cells;
  const auto& cells = global.cells();
  for (int i = 0; i < static_cast<int>(cells.size()); ++i)
    if (cells[static_cast<std::size_t>(i)] == CellState::kFree) free_cells.push_back(i);
  std::uniform_int_distribution<std::size_t> pick(0,
                                                  free_cells.empty() ? 0 : free_cells.size() - 1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> resolutions;
  for (double r : {0.025, 0.05, 0.1}) {
    const double ratio = std::max(r, global.resolution_m()) / std::min(r, global.resolution_m());
    if (ratio <= 4.0 + 1e-9) resolutions.push_back(r);
  }
  WindowTrial t;
  for (int attempt = 0; attempt < 200; ++attempt) {
    const int i = free_cells.empty() ? 0 : free_cells[pick(rng)];
    const Point2 c = global.geometry().CellCenter({i % global.width(), i / global.width()});
    const double yaw = NormalizeAngle(2 * kPi * unit(rng));
    const double size = o.min_size_m + (o.max_size_m - o.min_size_m) * unit(rng);
    double res = global.resolution_m();
    if (o.vary_resolution && !resolutions.empty())
      res = resolutions[std::min(resolutions.size() - 1,
                                 static_cast<std::size_t>(unit(rng) * resolutions.size()))];
    t.T_global_local = {c.x, c.y, yaw};
    t.local = CutWindowAt(global, t.T_global_local, size, res);
    const auto walls =
        std::count(t.local.cells().begin(), t.local.cells().end(), CellState::kOccupied);
    if (walls >= o.min_wall_cells) break;
  }
  // Degradation: each occupied cell dropped (to unknown), each free cell cluttered.
  for (CellState& s : t.local.mutable_cells()) {
    if (s == CellState::kOccupied && unit(rng) < o.drop_wall_fraction)
      s = CellState::kUnknown;
    else if (s == CellState::kFree && unit(rng) < o.clutter_fraction)
      s = CellState::kOccupied;
  }
  return t;
}

WindowOutcome Classify(const LocalizationResult& r, const Pose2& truth) {
  WindowOutcome out;
  if (r.candidates.empty() && r.status == LocalizationResult::kNotLocalized) return out;
  const Pose2& e = r.T_global_local;
  out.error_m = std::hypot(e.x - truth.x, e.y - truth.y);
  out.error_deg = std::abs(RadToDeg(AngleDifference(e.yaw_rad, truth.yaw_rad)));
  out.best_right = out.error_m < 0.15 && out.error_deg < 3.0;
  const bool localized = r.status == LocalizationResult::kLocalized;
  out.right = localized && out.best_right;
  out.wrong = localized && !out.best_right;
  return out;
}

}  // namespace floornav::localization::testing
