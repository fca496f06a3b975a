// The planner's search over the corner graph (corner_graph.h): A* with taut-path pruning (a
// shortest path bends only around a corner's blocked cell, so only that sector of its links
// is swept and followed), an ALT heuristic from landmark corners, and the goal's links, kept
// while the goal and the map stay the same.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "floornav/core/geometry.h"
#include "floornav/planning/internal/corner_graph.h"
#include "floornav/planning/internal/flat_index.h"
#include "floornav/planning/internal/lattice.h"

namespace floornav::planning::internal {

// The last goal anchor sweep: corners that see lattice point `lattice` tangentially (mask as
// the anchor's), with their distances.
struct GoalSweep {
  std::int32_t lattice = -1;
  unsigned mask = 0;
  std::vector<std::pair<std::int32_t, double>> links;
  ScanBox box;
};

// ALT: graph distances from each landmark corner, per lattice point (inf when unreachable).
struct Landmarks {
  // flat[lattice * source.size() + k]: graph distance from landmark k.
  std::vector<float> flat;
  std::vector<std::int32_t> source;

  void Clear() {
    flat.clear();
    source.clear();
  }
  // Up to `count` landmarks by farthest-point selection (every link of `g` is computed).
  void Build(const CornerGraph& g, int count);
  float At(std::int32_t lattice, std::size_t k) const {
    return flat[static_cast<std::size_t>(lattice) * source.size() + k];
  }
};

// Dijkstra over the full graph (every link computed) from one corner.
std::vector<float> GraphDistances(const CornerGraph& g, std::int32_t source);

// The outcome of a search from the start anchor to the goal anchor.
struct CornerPath {
  bool found = false;
  double cost = 0.0;                // with found: the cost from the start point to the goal
  std::vector<Point2> points;       // with found: lattice points, start point to goal point
  std::int64_t expanded_nodes = 0;  // A* expansions
};

// A* over the corners; the start anchor sees every direction, the goal is reached through the
// corners that see the goal anchor (`sweep` caches them across queries with the same goal;
// `records` is the search's scratch map).
CornerPath SearchCorners(const CornerGraph& g, const Landmarks& landmarks, const Anchor& start,
                         const Anchor& goal, GoalSweep* sweep, FlatIndex* records);

}  // namespace floornav::planning::internal
