// The explorer (DESIGN §5, kExplore): which frontier between free and unknown space to drive to
// next, which targets are done, and when an exploration ends. It plans nothing itself: the
// navigator plans to the ranked targets in order and reports the ones it could not reach with
// MarkVisited. A survey of one room (a mission's, before the kidnapping) chooses its targets
// with NextSurveyTarget instead.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "floornav/core/clock.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/mapping/vote_grid.h"
#include "floornav/planning/planner.h"

namespace floornav::nav {

struct ExploreOptions {
  std::string strategy = "frontier";   // "frontier" or "paper" (an unreachable goal)
  int min_frontier_cells = 6;          // smaller frontier clusters are ignored
  double frontier_reached_m = 0.5;     // a frontier target counts as visited this close
  double target_check_period_s = 2.0;  // how often the frontier target is re-evaluated
  double size_weight_m = 0.02;         // cost = distance - size_weight_m * cluster cells
  // "paper": the unreachable goal when Explore() is given none, this far ahead of the robot.
  double paper_goal_distance_m = 40.0;
  double max_time_s = 0.0;  // 0 = unlimited; then the exploration ends as reached
};
Expected<void> Validate(const ExploreOptions& o);

template <class V>
void VisitFields(ExploreOptions& o, V& v) {
  v("strategy", o.strategy);
  v("min_frontier_cells", o.min_frontier_cells);
  v("frontier_reached_m", o.frontier_reached_m);
  v("target_check_period_s", o.target_check_period_s);
  v("size_weight_m", o.size_weight_m);
  v("paper_goal_distance_m", o.paper_goal_distance_m);
  v("max_time_s", o.max_time_s);
}

// The survey's frontier choice (Explorer::NextSurveyTarget): frontier cells of the robot's map
// (free cells next to unknown ones, where the floor was seen but the walls beyond the mapping
// range were not) around a centre and in its line of sight, scored by their neighbours.
struct SurveyOptions {
  double radius_m = 5.0;     // frontier cells farther than this from the centre are ignored
  double done_m = 1.5;       // frontier cells this close to a visited target are done
  double neighbour_m = 1.0;  // a cell's neighbours: the frontier cells closer than this
  int min_cells = 12;        // cells with fewer neighbours (itself included) are ignored
  double cells_per_m = 3.0;  // score: neighbours less this many per metre from the robot
};
Expected<void> Validate(const SurveyOptions& o);

template <class V>
void VisitFields(SurveyOptions& o, V& v) {
  v("radius_m", o.radius_m);
  v("done_m", o.done_m);
  v("neighbour_m", o.neighbour_m);
  v("min_cells", o.min_cells);
  v("cells_per_m", o.cells_per_m);
}

// A frontier worth driving to: the cell nearest its centroid the robot can stand on.
struct FrontierTarget {
  double cost = 0.0;  // distance from the robot - size_weight_m * the cluster's cells
  Point2 target;
};

class Explorer {
 public:
  explicit Explorer(const ExploreOptions& options) : options_(options) {}

  // A new exploration at `now`: no frontier visited yet, no look-around done. `paper`: head for
  // an unreachable goal instead of frontiers.
  void Start(bool paper, Timestamp now);
  // A goal that is not an exploration (frontier choice off).
  void StopPaper() { paper_ = false; }
  bool paper() const { return paper_; }

  // The frontier clusters of `map` (min_frontier_cells or more) the robot can stand in
  // (`cspace` not blocked), away from every visited target, cheapest first. Deterministic: ties
  // keep no particular order but the same input gives the same order.
  std::vector<FrontierTarget> RankFrontiers(const mapping::OccupancyGrid& map,
                                            const planning::CSpaceGrid& cspace, Point2 robot) const;
  // A target reached, found stale or unreachable: it and its surroundings are not chosen again
  // in this exploration.
  void MarkVisited(Point2 target) { visited_.push_back(target); }
  const std::vector<Point2>& visited() const { return visited_; }

  // The survey's next target (SurveyOptions): of the frontier cells of `map` within radius_m
  // of `centre`, in its line of sight (the room it stands in) and not done, the one with the
  // best score; the first of equal scores in row-major order. nullopt when no cell has
  // min_cells neighbours.
  std::optional<Point2> NextSurveyTarget(const mapping::OccupancyGrid& map, Point2 centre,
                                         Point2 robot, const SurveyOptions& survey) const;

  // Whether the exploration has run for longer than max_time_s (never when 0).
  bool TimeUp(Timestamp now) const;
  // Whether target_check_period_s has passed since the last NoteCheck.
  bool CheckDue(Timestamp now) const;
  void NoteCheck(Timestamp now) { last_check_ = now; }
  // A target no longer free or no longer next to unknown space (`resolution_m` around it).
  static bool TargetStale(const mapping::VoteGrid& live, Point2 target, double resolution_m);

  // The look-around done before an exploration may end with no frontier in view.
  bool looked_around() const { return looked_around_; }
  void set_looked_around(bool done) { looked_around_ = done; }

  // The unreachable goal of the "paper" strategy: `given`, else paper_goal_distance_m ahead.
  Point2 PaperGoal(const Pose2& T_map_base, std::optional<Point2> given) const;

 private:
  bool Visited(Point2 target) const;
  std::vector<Point2> SurveyFrontier(const mapping::OccupancyGrid& map, Point2 centre,
                                     const SurveyOptions& survey) const;

  ExploreOptions options_;
  bool paper_ = false;
  bool looked_around_ = false;
  std::vector<Point2> visited_;
  Timestamp start_{0};
  Timestamp last_check_{0};
};

}  // namespace floornav::nav
