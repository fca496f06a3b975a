// Acceptance: many random reachable goals per world, each judged against the ground truth.
#pragma once

#include <functional>
#include <string>

#include "floornav/core/error.h"
#include "floornav/eval/acceptance_options.h"
#include "floornav/eval/acceptance_report.h"
#include "floornav/eval/rig.h"
#include "floornav/eval/run_config.h"

namespace floornav::eval {

// What the run shows as it goes, for the app to draw and write (empty: nothing). An error
// returned here ends the run with that error.
struct AcceptanceOutputs {
  // A goal not reached or with collisions, before the next goal resets the map: its map, its
  // own rows (phase goalN), the navigator's last path, the start and the goal.
  std::function<Expected<void>(const std::string& world, int goal_number, const RunPicture&)>
      missed_goal;
  // A world done: its final map, every row of the world, the last path and all its goals, and
  // the walking people's loops.
  std::function<Expected<void>(const std::string& world, const RunPicture&,
                               const std::vector<std::vector<Point2>>& people)>
      world_done;
};

// Each world: the robot starts at the world's start (pose known), then drives to one random
// goal after the other (reachable in the true map, between min and max distance from where it
// stands), with a fresh map for each goal unless keep_map. A goal counts as reached when the
// navigator says so and the robot truly stands within kReachedToleranceM of it; not reached in
// time or failed counts as failed. Worlds are options.worlds (which must not be empty).
Expected<AcceptanceReport> RunAcceptance(const AcceptanceOptions& options, const RunConfig& config,
                                         bool show_progress, const AcceptanceOutputs& outputs = {});

}  // namespace floornav::eval
