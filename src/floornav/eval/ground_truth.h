// Ground truth for one simulated world: the true map (sim::RasterizeWorld) and a planner on it
// with the navigator's robot, for checking goals, drawing random reachable ones and measuring
// the shortest path a run is compared with.
#pragma once

#include <functional>
#include <optional>
#include <random>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/nav/navigator_options.h"
#include "floornav/planning/planner.h"
#include "floornav/sim/world.h"

namespace floornav::eval {

struct GroundTruth {
  mapping::OccupancyGrid grid;
  planning::VisibilityPlanner planner;
  // ROS map worlds: the map itself; goals must be free there. Its unknown parts are already
  // obstacles of `grid` when the world makes them solid (GridWalls::solid_unknown, the default);
  // when it renders them as floor, this keeps them out of the reachable floor all the same.
  std::optional<mapping::OccupancyGrid> source_map;

  // The true map at resolution_m and the planner with the navigator's robot width and margin
  // (unknown space is an obstacle, goals in obstacles are rejected).
  static Expected<GroundTruth> Make(const sim::World& world, const nav::NavigatorOptions& nav,
                                    double resolution_m);

  // Free in the true map (and in the source map of a ROS map world).
  bool Free(Point2 p) const;

  // A goal the operator gave: inside the world, on floor the robot can stand on, and (when
  // `from` is given) reachable from there. kGoalBlocked / kNoPath name the goal and the reason.
  Expected<void> CheckGoal(Point2 goal, const char* which, std::optional<Point2> from) const;

  // The shortest path's length in the true map (with the escape from a blocked start), or
  // nullopt when there is none.
  std::optional<double> Shortest(Point2 a, Point2 b) const;

  // The nearest point within max_m of `from` where the robot can stand (C-space free) and
  // `accept` holds, nearest first on a ring search of grid cells; nullopt when there is none.
  std::optional<Point2> NearestOpen(Point2 from, double max_m,
                                    const std::function<bool(Point2)>& accept) const;

  // A random point the robot can stand on (C-space free) and reach from `from`, between the
  // distances; nullopt after `tries` draws.
  std::optional<Point2> RandomReachable(std::mt19937_64& rng, Point2 from, double min_m,
                                        double max_m, int tries = 4000) const;
};

}  // namespace floornav::eval
