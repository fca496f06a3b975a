// People for any world: N walking people on random closed loops through the world's free
// floor, so that every building (a ROS map world has none of its own) has movers for the
// sonar stop, giving way and transient obstacles.
//
// Loops are drawn from the options' seed alone (same world and options: the same people):
// a loop joins a few random anchor points of the floor where a person fits (the person's
// radius plus a clearance from every static obstacle, and in a ROS map world only where the
// map is known free) by shortest grid paths in that floor, shortened to straight legs that
// stay in it. Every person walks in the connected floor the robot starts in (when the start
// has room for a person; else the largest one) and stands clear of the robot's start at time 0.
#pragma once

#include "floornav/core/error.h"
#include "floornav/sim/world.h"

namespace floornav::sim {

// CrowdOptions (world.h: the world format's `crowd` key) says how many and how they walk.

// Appends options.count people to world.people (the world's own people stay). kConfig for
// invalid options; kNoPath when the world has no floor where a person fits, or too little of
// it to draw a loop.
Expected<void> AddCrowd(World& world, const CrowdOptions& options);

}  // namespace floornav::sim
