// The explorer (DESIGN §5, kExplore): which view of the frontiers between known free floor and
// unknown space to drive to next, which frontiers are given up, and when an exploration ends.
// A frontier is reached through a viewpoint from which it lies in the camera's footprint (not
// by driving onto it): the views are ranked by the unknown floor they map per metre of path
// (view_choice.h). A frontier cell the camera did not map from one view is tried from another
// before it is dropped. It plans nothing itself: the navigator plans to the ranked views in
// order and reports those it could not reach (ViewUnreachable) or looked from (ViewLooked). A
// survey of one room (a mission's, before the kidnapping) chooses its targets with NextSurveyTarget
// instead.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "floornav/core/clock.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/mapping/vote_grid.h"
#include "floornav/nav/grid_tools.h"
#include "floornav/nav/view_choice.h"
#include "floornav/planning/planner.h"

namespace floornav::nav {

struct ExploreOptions {
  std::string strategy = "frontier";   // "frontier" or "paper" (an unreachable goal)
  int min_frontier_cells = 6;          // smaller clusters of frontier cells are not frontiers
  double target_check_period_s = 2.0;  // how often the chosen view is re-evaluated
  // "frontier": the views weighed at each viewpoint (headings evenly spaced), the viewpoints'
  // lattice spacing (the robot's own place is one too), and the least unknown floor a view
  // must map to be worth driving to.
  int headings = 16;
  double viewpoint_spacing_m = 0.3;
  double min_gain_m2 = 0.3;
  // A view's score: the unknown floor it maps over its cost, the path length plus view_cost_m
  // (stopping and looking) plus turn_cost_m_per_rad per radian turned on arrival.
  double view_cost_m = 1.0;
  double turn_cost_m_per_rad = 0.3;
  // The chosen view is given up (and another chosen) once what it would map fell below this
  // fraction of what it promised (seen on the way).
  double stale_fraction = 0.3;
  // At a view the robot stands still look_dwell_s; the unknown cells it covered that are still
  // unknown then count one failed look; a cell after view_tries failed looks (from different
  // views) is dropped. A view reached or unreachable is not chosen again, nor any within
  // tried_radius_m and one heading step of it.
  double look_dwell_s = 0.5;
  int view_tries = 2;
  double tried_radius_m = 0.5;
  // Recoveries that ran out on the way to a view (a door the robot could not pass) give that
  // view up and the exploration goes on with another, at most this many times; then the
  // exploration fails as any goal does.
  int stuck_views = 3;
  // A view not reached within view_timeout_s plus view_timeout_s_per_m per metre of its path
  // over known floor is given up (not chosen again): a plan that keeps changing between a way
  // through a narrow place and a long way round through unknown space gets nowhere.
  double view_timeout_s = 20.0;
  double view_timeout_s_per_m = 5.0;
  // How much farther from mapped obstacles a viewpoint stands than the planner's robot with its
  // safety margin: a robot that arrives facing an obstacle nearer than the sonar's stop distance
  // is stopped short of the view.
  double stand_extra_m = 0.25;
  // "paper": the unreachable goal when Explore() is given none, this far ahead of the robot.
  double paper_goal_distance_m = 40.0;
  double max_time_s = 0.0;  // 0 = unlimited; then the exploration ends as reached
};
Expected<void> Validate(const ExploreOptions& o);

template <class V>
void VisitFields(ExploreOptions& o, V& v) {
  v("strategy", o.strategy);
  v("min_frontier_cells", o.min_frontier_cells);
  v("target_check_period_s", o.target_check_period_s);
  v("headings", o.headings);
  v("viewpoint_spacing_m", o.viewpoint_spacing_m);
  v("min_gain_m2", o.min_gain_m2);
  v("view_cost_m", o.view_cost_m);
  v("turn_cost_m_per_rad", o.turn_cost_m_per_rad);
  v("stale_fraction", o.stale_fraction);
  v("look_dwell_s", o.look_dwell_s);
  v("view_tries", o.view_tries);
  v("tried_radius_m", o.tried_radius_m);
  v("stuck_views", o.stuck_views);
  v("view_timeout_s", o.view_timeout_s);
  v("view_timeout_s_per_m", o.view_timeout_s_per_m);
  v("stand_extra_m", o.stand_extra_m);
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

// A place to look from and the way to look: the robot stands at pose (a free cell of the map it
// can reach through known floor) facing pose.yaw_rad.
struct ExploreView {
  Pose2 pose;
  double gain_m2 = 0.0;  // unknown floor inside the camera's footprint from there
  double path_m = 0.0;   // path length from the robot through known free C-space
  double score = 0.0;    // gain over cost (ExploreOptions::view_cost_m)
};

// The room a view needs: its viewpoint stand_m from every obstacle of the map (the planner's
// robot with its safety margin), the way there pass_m (a door the planner squeezes through).
struct ViewReach {
  double stand_m = 0.33;
  double pass_m = 0.25;
};

// What became of a frontier cluster (Explorer::FrontierFates, ExplorePicture).
enum class FrontierFate {
  kOpen,       // still worth a view
  kDropped,    // its unknown cells all failed view_tries looks
  kOutOfView,  // no reachable viewpoint within the camera's range (known at the end only)
  kTooLittle,  // no view maps min_gain_m2 of it (known at the end only)
};
const char* ToString(FrontierFate fate);  // "open", "dropped", "out_of_view", "too_little"

// Why an exploration found no view worth driving to: the frontier clusters still in the map,
// each for its first reason.
struct ExploreEnd {
  int frontiers = 0;    // clusters of min_frontier_cells or more left
  int dropped = 0;      // ... whose unknown cells all failed view_tries looks
  int out_of_view = 0;  // ... no reachable viewpoint within the camera's range
  int too_little = 0;   // ... no view maps min_gain_m2 of them (behind obstacles, or tried)
  int view_tries = 0;   // ExploreOptions::view_tries
  std::string Describe() const;  // "no frontier left ..." with the counts
  // The counts of `fates` (Explorer::FrontierFates); kOpen is not counted as a reason.
  static ExploreEnd Count(const std::vector<FrontierFate>& fates, int view_tries);
};

// One frontier cluster as the operator sees it: a bounded sample of its cells.
struct PictureFrontier {
  Point2 centroid;
  int size_cells = 0;
  std::vector<Point2> cells;  // evenly strided over the cluster's cells (ExplorePicture caps)
  FrontierFate fate = FrontierFate::kOpen;
};

// The exploration's picture for the operator (Explorer::Picture): the frontier clusters, those
// given up with why, the viewpoints no plan reached, and the chosen view. Built when the view is
// chosen (not every cycle) and shared read-only, so copying a NavigatorState stays cheap. Bounded
// so the page's JSON stays small: at most kMaxFrontiers clusters (the largest), kMaxCells cells
// over all of them (every cluster keeps at least kMinCellsPerFrontier, its centroid and size
// always exact) and the last kMaxUnreachable unreachable viewpoints.
struct ExplorePicture {
  static constexpr std::size_t kMaxFrontiers = 64;
  static constexpr std::size_t kMaxCells = 1200;
  static constexpr std::size_t kMinCellsPerFrontier = 4;
  static constexpr std::size_t kMaxUnreachable = 64;
  static constexpr std::size_t kOutlineRays = 24;

  double cell_m = 0.05;                    // the map's cell size (a frontier cell's side)
  std::vector<PictureFrontier> frontiers;  // largest first
  int frontiers_total = 0;                 // clusters in the map (frontiers may hold fewer)
  std::vector<Point2> unreachable;         // viewpoints no plan reached, oldest first
  std::optional<ExploreView> view;         // the view chosen (none once the exploration ended)
  // The camera's floor footprint from the view (map frame): the far ends of its rays, then their
  // near ends back, at most 2 * kOutlineRays points; empty without a view.
  std::vector<Point2> view_outline;
  // The index in `frontiers` of the cluster with the most cells inside the view's footprint
  // (range and bearing only, walls not considered); -1 without a view or when none is inside.
  int view_frontier = -1;
};

class Explorer {
 public:
  explicit Explorer(const ExploreOptions& options) : options_(options) {}

  // What the camera maps from a pose ("frontier" views are weighed with it).
  void SetFootprint(ViewFootprint footprint) { footprint_ = std::move(footprint); }
  const ViewFootprint& footprint() const { return footprint_; }

  // A new exploration at `now`: no view tried, no cell dropped, no look-around done. `paper`:
  // head for an unreachable goal instead of frontiers.
  void Start(bool paper, Timestamp now);
  // A goal that is not an exploration (frontier choice off).
  void StopPaper() { paper_ = false; }
  bool paper() const { return paper_; }

  // The best views of `map` (at most max_views, best score first, their places at least
  // tried_radius_m apart): viewpoints on free cells the robot can stand on (`clearance`) and
  // reach over free cells (and the unknown ones within 0.6 m of it), near a
  // frontier (a cluster of min_frontier_cells free cells next to unknown ones), at every
  // heading, not tried yet, mapping at least min_gain_m2 of unknown floor that is not dropped.
  // Deterministic for the same inputs.
  std::vector<ExploreView> RankViews(const mapping::OccupancyGrid& map, const ViewReach& clearance,
                                     const Pose2& robot, int max_views) const;
  // The unknown floor (not dropped) the footprint covers from `view` in `map` now.
  double ViewGain(const mapping::OccupancyGrid& map, const Pose2& view) const;
  // Why RankViews finds nothing (or what is left when it does).
  ExploreEnd Remaining(const mapping::OccupancyGrid& map, const ViewReach& clearance,
                       const Pose2& robot) const;
  // Per cluster of `frontiers` (FindFrontiers of `map`), why no view maps it: kDropped,
  // kOutOfView or kTooLittle (the first that applies; Remaining counts them).
  std::vector<FrontierFate> FrontierFates(const mapping::OccupancyGrid& map,
                                          const ViewReach& clearance, const Pose2& robot,
                                          const std::vector<Frontier>& frontiers) const;
  // The picture of `frontiers` (FindFrontiers of `map`) with the current view: each cluster's
  // fate from `fates` (parallel to `frontiers`), or when `fates` is empty kDropped for a cluster
  // whose unknown cells all failed view_tries looks and kOpen for the others.
  ExplorePicture Picture(const mapping::OccupancyGrid& map, const std::vector<Frontier>& frontiers,
                         const std::vector<FrontierFate>& fates) const;

  // A view the robot could not reach: not chosen again.
  void ViewUnreachable(const Pose2& view) { unreachable_.push_back(view.translation()); }
  // The robot looked from `view`: not chosen again, and every unknown cell of `map` in its
  // footprint counts a failed look.
  void ViewLooked(const mapping::OccupancyGrid& map, const Pose2& view);
  // Cells dropped so far (view_tries failed looks).
  int DroppedCells() const;
  // The robot got stuck on the way to the current view: true when the exploration may give it
  // up and go on (stuck_views not used up; the view is then unreachable and none is current).
  bool GiveUpStuckView();

  // The view being driven to (or looked from) and when its look ends.
  const std::optional<ExploreView>& current() const { return current_; }
  void SetCurrent(std::optional<ExploreView> view) { current_ = std::move(view); }
  void StartLook(Timestamp now) { look_until_ = now + FromSeconds(options_.look_dwell_s); }
  bool Looking(Timestamp now) const { return look_until_ && now < *look_until_; }
  bool LookDone(Timestamp now) const { return look_until_ && now >= *look_until_; }
  void EndLook() { look_until_.reset(); }

  // Survey targets driven to (the survey's "done" places).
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
  // The look-around done before an exploration may end with no frontier in view.
  bool looked_around() const { return looked_around_; }
  void set_looked_around(bool done) { looked_around_ = done; }

  // The unreachable goal of the "paper" strategy: `given`, else paper_goal_distance_m ahead.
  Point2 PaperGoal(const Pose2& T_map_base, std::optional<Point2> given) const;

 private:
  // Whether a view from `place` facing `heading` was looked from or found unreachable.
  bool Tried(Point2 place, double heading) const;
  // The world cell at p dropped (view_tries failed looks); the dropped cells of `map`.
  bool DroppedAt(Point2 p, double resolution_m) const;
  // Whether every unknown 4-neighbour of the cluster's cells is dropped.
  bool AllDropped(const mapping::OccupancyGrid& map, const Frontier& frontier) const;
  std::vector<std::uint8_t> DroppedMask(const mapping::OccupancyGrid& map) const;
  std::vector<Point2> SurveyFrontier(const mapping::OccupancyGrid& map, Point2 centre,
                                     const SurveyOptions& survey) const;

  ExploreOptions options_;
  bool paper_ = false;
  bool looked_around_ = false;
  std::vector<Point2> visited_;
  ViewFootprint footprint_;
  std::vector<Pose2> tried_;                            // views looked from
  std::vector<Point2> unreachable_;                     // viewpoints no plan reached
  std::unordered_map<std::int64_t, int> failed_looks_;  // by world cell (CellKey)
  std::optional<ExploreView> current_;
  std::optional<Timestamp> look_until_;
  int stuck_views_ = 0;  // views given up by GiveUpStuckView in this exploration
  Timestamp start_{0};
  Timestamp last_check_{0};
};

}  // namespace floornav::nav
