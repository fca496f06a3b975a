// The mission's survey before the kidnapping: the robot drives towards the unmapped edges of the
// floor it has seen around the first goal, so that the room it will be carried within is mapped.
#pragma once

#include <optional>
#include <vector>

#include "floornav/core/geometry.h"
#include "floornav/eval/ground_truth.h"
#include "floornav/eval/phase.h"
#include "floornav/eval/rig.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::eval {

// The next frontier to drive towards, chosen as the survey chooses it
// (nav::Explorer::NextSurveyTarget with nav::SurveyOptions' scoring): frontier cells of the
// navigator's map (its own map, not the truth) within survey_radius_m of `centre` and in its
// line of sight, away from the targets already driven to; the one with the most frontier cells
// around it, less 3 cells per metre to drive. nullopt when no cluster of min_cells is left.
std::optional<Point2> NextSurveyTarget(const mapping::OccupancyGrid& map, Point2 centre,
                                       Point2 robot, double survey_radius_m,
                                       const std::vector<Point2>& visited, int min_cells);

// From where the robot stands, it drives (the navigator plans and follows on its own map)
// towards the explorer's next survey target (nav::SurveyOptions' defaults) until it is within 1.2 m
// of it (the camera looks at the unmapped walls behind it on the way), then towards the next one,
// within survey_s simulated seconds (or until Rig::StopRequested). No turning in place (the pose
// tracker drifts in heading while the robot turns on the spot). Fills the phase "survey"; returns
// the number of targets driven to.
int SurveyRoom(Rig& r, double survey_s, const GroundTruth& truth, PhaseProgress progress,
               PhaseReport& report);

}  // namespace floornav::eval
