#include "floornav/planning/planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <opencv2/imgproc.hpp>

#include "floornav/planning/internal/corner_graph.h"
#include "floornav/planning/internal/corner_search.h"
#include "floornav/planning/internal/cspace.h"
#include "floornav/planning/internal/lattice.h"

namespace floornav::planning {

using internal::Anchor;
using internal::CellView;
using internal::Links;

Expected<void> Validate(const PlannerOptions& o) {
  if (!std::isfinite(o.robot_width_m) || o.robot_width_m < 0.0) {
    return MakeError(ErrorCode::kInvalidArgument, "robot_width_m must be >= 0, got {}",
                     o.robot_width_m);
  }
  if (!std::isfinite(o.safety_margin_m) || o.safety_margin_m < 0.0) {
    return MakeError(ErrorCode::kInvalidArgument, "safety_margin_m must be >= 0, got {}",
                     o.safety_margin_m);
  }
  if (!std::isfinite(o.smoothing_m) || o.smoothing_m < 0.0) {
    return MakeError(ErrorCode::kInvalidArgument, "smoothing_m must be >= 0, got {}",
                     o.smoothing_m);
  }
  if (!std::isfinite(o.max_escape_m) || o.max_escape_m < 0.0) {
    return MakeError(ErrorCode::kInvalidArgument, "max_escape_m must be >= 0, got {}",
                     o.max_escape_m);
  }
  if (o.unknown != "free" && o.unknown != "obstacle") {
    return MakeError(ErrorCode::kInvalidArgument,
                     "unknown must be \"free\" or \"obstacle\", got \"{}\"", o.unknown);
  }
  if (!std::isfinite(o.unknown_cost) || o.unknown_cost < 1.0) {
    return MakeError(ErrorCode::kInvalidArgument, "planning: unknown_cost must be >= 1, got {}",
                     o.unknown_cost);
  }
  if (o.goal_in_obstacle != "reject" && o.goal_in_obstacle != "nearest") {
    return MakeError(ErrorCode::kInvalidArgument,
                     "goal_in_obstacle must be \"reject\" or \"nearest\", got \"{}\"",
                     o.goal_in_obstacle);
  }
  if (o.landmarks < 0 || o.landmarks > 32) {
    return MakeError(ErrorCode::kInvalidArgument, "landmarks must be 0..32, got {}", o.landmarks);
  }
  if (o.cspace_subcells < 1 || o.cspace_subcells > 4) {
    return MakeError(ErrorCode::kInvalidArgument, "cspace_subcells must be 1..4, got {}",
                     o.cspace_subcells);
  }
  return {};
}

double Length(const std::vector<Point2>& waypoints) {
  double length = 0.0;
  for (std::size_t i = 1; i < waypoints.size(); ++i) {
    length += Distance(waypoints[i - 1], waypoints[i]);
  }
  return length;
}

bool CSpaceGrid::IsBlocked(Point2 p_map) const {
  if (blocked.empty() || !IsFinite(p_map)) return true;
  const auto c = geometry.WorldToCell(p_map);
  if (!c) return true;
  return blocked.at<std::uint8_t>(c->y, c->x) != 0;
}

// The planner: the graph (C-space, corners, link cache) and the search's state across queries
// (landmarks, the goal's links, the A* records), behind one lock.
struct VisibilityPlanner::Impl {
  PlannerOptions options;
  bool has_map = false;
  mutable std::mutex mu;
  internal::CornerGraph graph;
  internal::Landmarks landmarks;
  mutable internal::GoalSweep goal_sweep;
  mutable internal::FlatIndex rec_slot;  // per-query A* record of each lattice point reached

  void Build(const mapping::OccupancyGrid& grid) {
    graph.Build(grid, options);
    goal_sweep = internal::GoalSweep{};
    has_map = true;
    landmarks.Clear();
    if (options.precompute_graph || options.landmarks > 0) {
      for (std::size_t i = 0; i < graph.codes.size(); ++i) {
        if (graph.codes[i]) graph.LinksOf(static_cast<std::int32_t>(i));
      }
    }
    if (options.landmarks > 0) landmarks.Build(graph, options.landmarks);
  }

  // The start's and the goal's anchors: a start in the grown zone escapes to the nearest free
  // point; a goal there is rejected or moved (goal_in_obstacle). Sets result's start_used,
  // goal_used, start_escaped and goal_moved; fails when the two are not connected.
  Expected<std::pair<Anchor, Anchor>> Ends(Point2 start_map, Point2 goal_map,
                                           PlanResult* result) const;
  // The result for a path of lattice points from the start point to the goal point.
  PlanResult Finish(const Anchor& start, const Anchor& goal, std::vector<Point2> lattice_points,
                    PlanResult result) const;
};

VisibilityPlanner::VisibilityPlanner(PlannerOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
}
VisibilityPlanner::~VisibilityPlanner() = default;
VisibilityPlanner::VisibilityPlanner(VisibilityPlanner&&) noexcept = default;
VisibilityPlanner& VisibilityPlanner::operator=(VisibilityPlanner&&) noexcept = default;

const PlannerOptions& VisibilityPlanner::options() const { return impl_->options; }
bool VisibilityPlanner::HasMap() const { return impl_->has_map; }
const CSpaceGrid& VisibilityPlanner::CSpace() const { return impl_->graph.cs; }

Expected<void> VisibilityPlanner::SetMap(const mapping::OccupancyGrid& grid) {
  if (auto ok = Validate(impl_->options); !ok) return ok;
  if (auto ok = mapping::Validate(grid.geometry()); !ok) return ok;
  if (grid.width() <= 0 || grid.height() <= 0) {
    return MakeError(ErrorCode::kInvalidArgument, "planning: the map is empty ({} x {} cells)",
                     grid.width(), grid.height());
  }
  const int k = impl_->options.exact ? 1 : impl_->options.cspace_subcells;
  const double cells = static_cast<double>(grid.width()) * k * grid.height() * k;
  if (cells > 1.5e8) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "planning: the C-space would have {:.0f} cells (at most 1.5e8); use fewer "
                     "cspace_subcells",
                     cells);
  }
  std::lock_guard lock(impl_->mu);
  impl_->Build(grid);
  return {};
}

Expected<void> VisibilityPlanner::UpdateMap(const mapping::OccupancyGrid& grid) {
  Impl& m = *impl_;
  const auto& g0 = m.graph.raw.geometry();
  const auto& g1 = grid.geometry();
  if (!m.has_map || g0.width != g1.width || g0.height != g1.height ||
      g0.resolution_m != g1.resolution_m || !(g0.origin == g1.origin)) {
    return SetMap(grid);
  }
  std::lock_guard lock(m.mu);
  if (!m.graph.Update(grid)) return {};
  m.goal_sweep = internal::GoalSweep{};
  m.landmarks.Clear();
  return {};
}

bool VisibilityPlanner::IsSegmentFree(Point2 a_map, Point2 b_map) const {
  const Impl& m = *impl_;
  if (!m.has_map || !IsFinite(a_map) || !IsFinite(b_map)) return false;
  const Point2 a = m.graph.ToLattice(a_map), b = m.graph.ToLattice(b_map);
  if (!m.graph.Inside(a) || !m.graph.Inside(b)) return false;
  return internal::SegmentVisible(m.graph.View(), a, b);
}

bool VisibilityPlanner::IsPathFree(const Path& path) const {
  if (path.waypoints.empty()) return false;
  if (path.waypoints.size() == 1) return IsSegmentFree(path.waypoints[0], path.waypoints[0]);
  for (std::size_t i = 1; i < path.waypoints.size(); ++i) {
    if (!IsSegmentFree(path.waypoints[i - 1], path.waypoints[i])) return false;
  }
  return true;
}

std::vector<Point2> VisibilityPlanner::GraphNodes() const {
  const Impl& m = *impl_;
  std::vector<Point2> out;
  for (std::size_t i = 0; i < m.graph.codes.size(); ++i) {
    if (m.graph.codes[i])
      out.push_back(m.graph.ToMap(m.graph.LatticePoint(static_cast<std::int32_t>(i))));
  }
  return out;
}

std::vector<std::pair<Point2, Point2>> VisibilityPlanner::GraphLinks() const {
  const Impl& m = *impl_;
  std::lock_guard lock(m.mu);
  std::vector<std::pair<Point2, Point2>> out;
  for (const Links& links : m.graph.slots) {
    const std::int32_t corner = links.corner;
    if (corner < 0) continue;
    const Point2 a = m.graph.ToMap(m.graph.LatticePoint(corner));
    for (std::int32_t v : links.to) {
      if (v > corner) out.emplace_back(a, m.graph.ToMap(m.graph.LatticePoint(v)));
    }
  }
  return out;
}

PlanStats VisibilityPlanner::Stats() const {
  const Impl& m = *impl_;
  std::lock_guard lock(m.mu);
  PlanStats s;
  s.graph_nodes = m.graph.node_count;
  s.graph_links = m.graph.link_count;
  return s;
}

Expected<std::pair<Anchor, Anchor>> VisibilityPlanner::Impl::Ends(Point2 start_map, Point2 goal_map,
                                                                  PlanResult* result) const {
  const Point2 s_lat = graph.ToLattice(start_map), g_lat = graph.ToLattice(goal_map);
  // Start: escape from the grown zone when needed.
  std::optional<Anchor> start = graph.MakeAnchor(s_lat);
  if (!start) {
    const auto escaped =
        graph.NearestFreePoint(s_lat, options.max_escape_m / graph.cell_m, nullptr);
    if (escaped) start = graph.MakeAnchor(*escaped);
    if (!start) {
      return MakeError(ErrorCode::kStartBlocked,
                       "planning: start ({:.3f}, {:.3f}) is inside a grown obstacle with no free "
                       "point within {} m (robot_width_m {} may be wider than the free space)",
                       start_map.x, start_map.y, options.max_escape_m, options.robot_width_m);
    }
    result->start_escaped = true;
  }
  const std::vector<std::int32_t> start_labels = graph.LabelsOf(*start);
  std::optional<Anchor> goal = graph.MakeAnchor(g_lat);
  if (!goal) {
    if (options.goal_in_obstacle == "reject") {
      return MakeError(ErrorCode::kGoalBlocked,
                       "planning: goal ({:.3f}, {:.3f}) is inside a grown obstacle", goal_map.x,
                       goal_map.y);
    }
    const auto moved =
        graph.NearestFreePoint(g_lat, std::numeric_limits<double>::infinity(), &start_labels);
    if (moved) goal = graph.MakeAnchor(*moved);
    if (!goal) {
      return MakeError(ErrorCode::kGoalBlocked,
                       "planning: goal ({:.3f}, {:.3f}) is inside a grown obstacle and no point "
                       "reachable from the start exists",
                       goal_map.x, goal_map.y);
    }
    result->goal_moved = true;
  }
  result->start_used = result->start_escaped ? graph.ToMap(start->point) : start_map;
  result->goal_used = result->goal_moved ? graph.ToMap(goal->point) : goal_map;
  const std::vector<std::int32_t> goal_labels = graph.LabelsOf(*goal);
  bool connected = false;
  for (auto l : goal_labels) {
    connected |= std::find(start_labels.begin(), start_labels.end(), l) != start_labels.end();
  }
  if (!connected) {
    return MakeError(ErrorCode::kNoPath,
                     "planning: no path from ({:.3f}, {:.3f}) to ({:.3f}, {:.3f}): they lie in "
                     "separate free regions of the C-space",
                     result->start_used.x, result->start_used.y, result->goal_used.x,
                     result->goal_used.y);
  }
  return std::pair<Anchor, Anchor>{std::move(*start), std::move(*goal)};
}

PlanResult VisibilityPlanner::Impl::Finish(const Anchor& start, const Anchor& goal,
                                           std::vector<Point2> lattice_points,
                                           PlanResult result) const {
  const CellView view = graph.View();
  // Drop repeated points, then the anchor corners when the query point sees past them.
  std::vector<Point2> pts;
  for (const Point2& p : lattice_points) {
    if (pts.empty() || !(pts.back() == p)) pts.push_back(p);
  }
  if (pts.size() > 2 && start.Allows(pts[2] - pts[0]) &&
      internal::SegmentVisible(view, pts[0], pts[2])) {
    pts.erase(pts.begin() + 1);
  }
  if (pts.size() > 2 && goal.Allows(pts[pts.size() - 3] - pts.back()) &&
      internal::SegmentVisible(view, pts[pts.size() - 3], pts.back())) {
    pts.erase(pts.end() - 2);
  }
  result.path.waypoints.clear();
  for (const Point2& p : pts) result.path.waypoints.push_back(graph.ToMap(p));
  result.path.waypoints.front() = result.start_used;
  if (result.path.waypoints.size() > 1) result.path.waypoints.back() = result.goal_used;
  result.path.length_m = Length(result.path.waypoints);
  result.stats.graph_links = graph.link_count;
  result.stats.nodes_scanned = graph.scans_this_query;
  return result;
}

Expected<PlanResult> VisibilityPlanner::Plan(Point2 start_map, Point2 goal_map) const {
  const Impl& m = *impl_;
  const internal::CornerGraph& g = m.graph;
  if (!IsFinite(start_map) || !IsFinite(goal_map)) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "planning: start ({}, {}) or goal ({}, {}) "
                     "is not a finite number",
                     start_map.x, start_map.y, goal_map.x, goal_map.y);
  }
  if (!m.has_map) return MakeError(ErrorCode::kInvalidArgument, "planning: no map set");
  std::lock_guard lock(m.mu);
  g.scans_this_query = 0;
  const auto& geo = g.cs.geometry;
  if (!g.Inside(g.ToLattice(start_map))) {
    return MakeError(ErrorCode::kOutOfMap,
                     "planning: start ({:.3f}, {:.3f}) is outside the map [{:.3f}, {:.3f}] x "
                     "[{:.3f}, {:.3f}]",
                     start_map.x, start_map.y, geo.origin.x, geo.origin.x + geo.width_m(),
                     geo.origin.y, geo.origin.y + geo.height_m());
  }
  if (!g.Inside(g.ToLattice(goal_map))) {
    return MakeError(ErrorCode::kOutOfMap,
                     "planning: goal ({:.3f}, {:.3f}) is outside the map [{:.3f}, {:.3f}] x "
                     "[{:.3f}, {:.3f}]",
                     goal_map.x, goal_map.y, geo.origin.x, geo.origin.x + geo.width_m(),
                     geo.origin.y, geo.origin.y + geo.height_m());
  }
  g.ComputeLabels();
  PlanResult result;
  result.stats.graph_nodes = g.node_count;
  auto ends = m.Ends(start_map, goal_map, &result);
  if (!ends) return tl::unexpected(ends.error());
  const auto& [start, goal] = *ends;
  const Point2 sp = start.point, gp = goal.point;
  if (Distance(sp, gp) < 1e-12) return m.Finish(start, goal, {sp}, std::move(result));
  // The straight line when the start sees the goal; with unknown_cost it competes with the
  // graph's routes.
  const bool direct =
      start.Allows(gp - sp) && goal.Allows(sp - gp) && internal::SegmentVisible(g.View(), sp, gp);
  if (direct && g.unknown_extra <= 0.0) return m.Finish(start, goal, {sp, gp}, std::move(result));
  const internal::CornerPath path =
      internal::SearchCorners(g, m.landmarks, start, goal, &m.goal_sweep, &m.rec_slot);
  result.stats.expanded_nodes = path.expanded_nodes;
  if (direct && (!path.found || g.Cost(sp, gp) <= path.cost)) {
    return m.Finish(start, goal, {sp, gp}, std::move(result));
  }
  if (!path.found) {
    return MakeError(ErrorCode::kNoPath,
                     "planning: no path from ({:.3f}, {:.3f}) to ({:.3f}, {:.3f}) in the "
                     "visibility graph",
                     result.start_used.x, result.start_used.y, result.goal_used.x,
                     result.goal_used.y);
  }
  return m.Finish(start, goal, path.points, std::move(result));
}

}  // namespace floornav::planning
