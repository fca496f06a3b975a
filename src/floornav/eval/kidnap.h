// Where the mission carries the robot for its kidnapping (phase 3): a place the built map knows,
// or any clear reachable place.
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

// A place drawn without looking at the built map: the first random place that is free and clear
// in the true map, away from the people's loops, at least 1-3 m from where the robot stands
// (the farthest tier first) and reachable from there in the true map. Its coverage says how
// much of it the built map knows. nullopt when no place qualifies.
std::optional<KidnapChoice> PickRandomKidnapPose(std::mt19937_64& rng, const GroundTruth& truth,
                                                 const mapping::OccupancyGrid& built, Point2 from,
                                                 sim::Simulator& sim, double range_m);

}  // namespace floornav::eval
