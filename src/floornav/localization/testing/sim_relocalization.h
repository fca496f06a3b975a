// Test-only harness (library floornav_localization_simtesting): the mission's kidnapped robot
// in the simulator, with ground truth. A reference map is built along a tour through a world by
// the mission's own pipeline (rendered colour frames, the default vision profile, the exact
// floor camera, the frame integrator with a 3 m range, the 0.05 m vote grid); a local map is
// built the way the navigator's LocalizeStep does it (a turn in place, frames every 0.1 rad,
// optionally a short straight move and a second turn), in a frame of its own.
#pragma once

#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::localization::testing {

struct SimRelocalizationOptions {
  std::string world = "office";  // sim::LoadWorld name or file (people are removed)
  // "full": corridor and every room of the office; "corridor": the mission's goto phase (the
  // corridor, from the start to its east end, plus glances through the doors); "rooms": the
  // corridor and the two western rooms.
  std::string tour = "full";
  bool vision = true;          // segment the colour frames; false: the renderer's labels
  double max_range_m = 3.0;    // mapping.frame.max_range_m of the mission
  double tour_step_m = 0.1;    // frame spacing along the tour (0.5 m/s, a frame every 0.2 s)
  double tour_turn_rad = 0.1;  // and while turning on the tour
  double spin_step_rad = 0.1;  // LocalizeStep: 0.5 rad/s, a frame every 0.2 s
  double spin_rad = 2 * kPi + 0.3;
  double move_m = 0.0;             // after the turn: drive this far (where free), then turn again
  int moves = 1;                   // ... this many times (each along the clearest new heading)
  double local_max_range_m = 0.0;  // range of the local map's frames (0 = max_range_m)
  double spin_yaw_scale_error = 0.0;  // the local map's rotations scaled by (1 + this)
  bool half_resolution = false;       // 384x256 frames (4x cheaper to render), same optics
};

struct KidnapTrial {
  Pose2 true_start;              // world pose where the robot was put down
  Pose2 T_global_local;          // truth: local-map frame in the reference (= world) frame
  mapping::OccupancyGrid local;  // what the robot built
};

class SimRelocalization {
 public:
  static Expected<std::unique_ptr<SimRelocalization>> Make(const SimRelocalizationOptions& o);
  ~SimRelocalization();

  const mapping::OccupancyGrid& reference() const;  // built along the tour (world frame)
  const mapping::OccupancyGrid& truth() const;      // the world rasterised at 0.05 m
  // The mission's kidnap rule: free and 0.35 m clear in the truth, and 18 of the 25 points of a
  // 0.5 m lattice within 1 m free in the reference. nullopt after many failed draws.
  std::optional<Pose2> RandomKidnapPose(std::mt19937_64& rng) const;
  // The local map built at `start` (its frame: the start pose is the origin, yaw 0).
  KidnapTrial BuildLocalMap(const Pose2& start) const;

 private:
  SimRelocalization();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace floornav::localization::testing
