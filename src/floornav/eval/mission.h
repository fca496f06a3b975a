// The main job (`floornav mission`, `make demo`): the paper's whole system in the simulator.
//
//   1. calibration: the camera is calibrated in the simulator with the square (phase 1 and 2),
//      unless a camera file is given (the report says which camera was used);
//   2. go to the goal (or explore), mapping, replanning and stopping for the walking person;
//   3. kidnapped: the robot surveys the room it reached, is carried to another place (any
//      reachable one, or one the built map knows: MissionOptions::kidnap_spot), builds a fresh
//      local map, localizes against the map built so far and reaches a second goal.
// With MissionOptions::reference_map the navigator has that map as its reference from phase 2
// on, and phase 3 chooses the spot with it and relocalizes in it instead of the built map.
//
// The report's figures are measured against the simulator's ground truth: the true pose, the
// collision counter and the true map (sim::RasterizeWorld) with the same planner for the
// shortest path. The run returns what the output files show; it writes none (except the
// recording, MissionOptions::record_dir, which is written as the run goes): the caller keeps
// the autosaves it is handed and writes the final files.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/eval/mission_options.h"
#include "floornav/eval/mission_report.h"
#include "floornav/eval/rig.h"
#include "floornav/eval/run_config.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::eval {

struct MissionRun {
  MissionReport report;
  // The navigator's final map, every cycle's row, the first goal's plan then the final path,
  // the goals driven to and the robot's true pose at the end.
  RunPicture picture;
};

// What the caller hooks into a run; every member may be empty. All are called on the run's
// thread, after a driving cycle's command (CycleHooks::after_cycle's instant).
struct MissionHooks {
  CycleHooks cycle;  // watch and steer the driving phases' cycles (a live view, a recording)
  // Every MissionOptions::autosave_period_s simulated seconds of driving: the run so far (the
  // phases finished, the totals, the map, the trajectory, the report's `complete` false).
  std::function<void(MissionRun so_far)> autosave;
  // Polled every cycle; a reason ("SIGINT") ends the run at that cycle: the phase in progress is
  // reported as it stands, the later ones are not run, report.interrupted_by says why.
  std::function<std::optional<std::string>()> stop;
};

// Runs the mission; a progress display on stderr when show_progress. Errors: bad world or
// camera file (kNotFound, kParse, kConfig), a named goal the world lacks (kUsage), a goal that
// is blocked or cannot be reached (kGoalBlocked, kNoPath), the recording cannot start (kIo).
// A run stopped through hooks.stop is no error: it returns the run so far.
Expected<MissionRun> RunMission(const MissionOptions& options, const RunConfig& config,
                                bool show_progress, MissionHooks hooks = {});

}  // namespace floornav::eval
