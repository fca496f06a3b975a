// The live map (DESIGN §5): the vote grid the camera and the sonar build in the map frame, the
// obstacle marks the sonar and the bumper add for a while, the release of transient obstacles
// (a person on floor seen free), and the forgetting the navigator asks for when no route is left.
// What the planner sees is composed here (ComposePlanning) from the live map, the marks and the
// reference map.
#pragma once

#include <cstdint>
#include <optional>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "floornav/core/clock.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/frame_pipeline.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/mapping/vote_grid.h"
#include "floornav/nav/replan_options.h"

namespace floornav::nav {

class LiveMap {
 public:
  LiveMap(const mapping::VoteGridOptions& grid, const ReplanOptions& replan);

  const mapping::VoteGrid& votes() const { return live_; }
  // Forgets everything: votes, transient cells and marks (the robot was carried).
  void Clear();
  // A new goal: every barrier may be forgotten once again (ForgetWeakestBarrier).
  void NewGoal() { forgotten_cells_.clear(); }

  // Integrates a frame's floor mask seen from T_map_base (pipeline step 2); true when a cell
  // got a vote. With replanning.transient_obstacle_s, its obstacle votes on floor seen free
  // start transient cells.
  Expected<bool> IntegrateFrame(const mapping::FramePipeline& pipeline, const cv::Mat& mask,
                                const Pose2& T_map_base, Timestamp now);
  // The sonar votes of one scan's ranges from T_map_base (pipeline step 3); true when a cell
  // got a vote. False, nothing voted, when the pipeline's sonar does not vote or on an error.
  bool IntegrateSonar(const mapping::FramePipeline& pipeline, const std::vector<double>& ranges_m,
                      const Pose2& T_map_base);
  // Transient cells no frame has voted occupied for transient_obstacle_s, 1.5 m or more from
  // `robot`, become unknown; checked once a second. True when a cell was released.
  bool ReleaseTransientObstacles(Point2 robot, Timestamp now);

  // Obstacle points (base_link of T_map_base) kept for replanning.sonar_obstacle_lifetime_s.
  void Mark(const std::vector<Point2>& points_base, const Pose2& T_map_base, Timestamp now);
  void ClearMarks() { marks_.clear(); }
  // The live map's obstacle cells and the marks within `range_m` of T_map_base, in base_link.
  void AppendObstaclesNear(const Pose2& T_map_base, double range_m, std::vector<Point2>& out) const;

  // The planning grid: reference (optional) + live map + the marks still alive at `now`, padded
  // around `include` by replanning.planning_pad_m, in 4 m chunks.
  mapping::OccupancyGrid ComposePlanning(const mapping::OccupancyGrid* reference,
                                         const std::vector<Point2>& include, Timestamp now);
  // The live map with the marks still alive at `now` as obstacles, nothing padded: the
  // explorer weighs its views on it, so it sees what the planner avoids.
  mapping::OccupancyGrid WithMarks(Timestamp now);
  // The live map merged with the reference map, nothing padded.
  mapping::OccupancyGrid Snapshot(const mapping::OccupancyGrid* reference) const;

  // Obstacle cells farther than beyond_m from `robot` with a vote above above_vote (weaker
  // evidence) become unknown; with a reference map only those on its free cells. How many.
  int ForgetObstacles(double beyond_m, int above_vote, Point2 robot,
                      const mapping::OccupancyGrid* reference);
  // The obstacle cells of the weakest barrier between `robot` and `goal` (grid_tools.h, at the
  // planner's growth `radius_m`) become unknown, except those forgotten before during this goal
  // and the reference map's obstacles. How many.
  int ForgetWeakestBarrier(Point2 robot, Point2 goal, const mapping::OccupancyGrid* reference,
                           double radius_m, Timestamp now);

 private:
  struct TimedMark {
    Point2 p_map;
    Timestamp expires{0};
  };
  struct TransientCell {
    mapping::CellIndex cell;
    Timestamp last_seen;
  };

  std::vector<Point2> ActiveMarks(Timestamp now);
  void NoteTransientObstacles(Point2 robot, Timestamp now);
  bool FreeBehind(mapping::CellIndex cell, Point2 from) const;
  std::vector<std::uint8_t> BarrierEvidence(const mapping::GridGeometry& g,
                                            const mapping::OccupancyGrid* reference) const;

  mapping::VoteGridOptions grid_options_;
  ReplanOptions replan_;
  mapping::VoteGrid live_;  // map frame
  std::vector<TimedMark> marks_;
  // Obstacle cells standing on floor the camera saw free, by CellKey, with when a frame last
  // voted them occupied.
  std::unordered_map<std::int64_t, TransientCell> transient_cells_;
  std::vector<mapping::OccupiedVote> occupied_votes_;  // the last frame's (reused buffer)
  Timestamp last_transient_check_{0};
  std::unordered_set<std::int64_t> forgotten_cells_;  // ForgetWeakestBarrier's, this goal
};

// Obstacles nearer the robot than this are never forgotten (ForgetObstacles' last resort) nor
// released (ReleaseTransientObstacles).
inline constexpr double kForgetAllBeyondM = 1.5;

}  // namespace floornav::nav
