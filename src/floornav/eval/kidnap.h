// Where the mission carries the robot for its kidnapping (phase 3): a place the built map knows.
#pragma once

#include <optional>
#include <random>

#include "floornav/core/geometry.h"
#include "floornav/eval/coverage.h"
#include "floornav/eval/ground_truth.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/sim/simulator.h"
#include "floornav/sim/world.h"

namespace floornav::eval {

// p lies within the person's radius plus clearance_m of a walking person's loop.
bool NearPersonLoop(const sim::World& world, Point2 p, double clearance_m);

struct KidnapChoice {
  Pose2 pose;
  MappedCoverage coverage;
};

// Where the robot is carried: free and clear in the true map, away from the walking people's
// loops (a robot turning in place there would be walked into), at least 1-3 m from where it
// stands, and a place the built map knows: most of what the robot will see there by turning
// in place (walls and floor within range_m) is in the built map, with enough walls in range to
// be recognised. Of the places that qualify, the best known one is chosen (the farthest
// distance tier first). nullopt when no place qualifies.
std::optional<KidnapChoice> PickKidnapPose(std::mt19937_64& rng, const GroundTruth& truth,
                                           const mapping::OccupancyGrid& built, Point2 from,
                                           sim::Simulator& sim, double range_m);

}  // namespace floornav::eval
