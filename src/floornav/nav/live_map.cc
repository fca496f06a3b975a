#include "floornav/nav/live_map.h"

#include <algorithm>
#include <utility>

#include "floornav/nav/grid_tools.h"

namespace floornav::nav {

namespace {

// NoteTransientObstacles looks this far behind an obstacle cell for floor seen free: past a
// person's body (0.44 m across in the simulator's worlds), on the floor they hide.
constexpr double kTransientBehindM = 0.6;

std::int64_t CellKey(mapping::CellIndex c) {
  return (static_cast<std::int64_t>(c.y) << 32) ^ static_cast<std::uint32_t>(c.x);
}

}  // namespace

LiveMap::LiveMap(const mapping::VoteGridOptions& grid, const ReplanOptions& replan)
    : grid_options_(grid), replan_(replan), live_(grid) {}

void LiveMap::Clear() {
  live_ = mapping::VoteGrid(grid_options_);
  transient_cells_.clear();
  marks_.clear();
}

Expected<bool> LiveMap::IntegrateFrame(const mapping::FramePipeline& pipeline, const cv::Mat& mask,
                                       const Pose2& T_map_base, Timestamp now) {
  const bool track = replan_.transient_obstacle_s > 0;
  auto stats = pipeline.IntegrateMask(mask, T_map_base, live_, track ? &occupied_votes_ : nullptr);
  if (!stats) return tl::unexpected(stats.error());
  if (stats->free_cells + stats->occupied_cells == 0) return false;
  if (track) NoteTransientObstacles(T_map_base.translation(), now);
  return true;
}

// The last frame's obstacle votes on floor seen free before, with floor seen free all the way
// behind it too (kTransientBehindM farther from the robot), start a transient cell: an
// obstacle standing on open floor. Any obstacle vote on a transient cell renews it. Behind a
// wall's foot lies the wall (never seen as floor, or mapped from its other side), so a wall cell
// that flips from free to occupied as the view changes is not one.
void LiveMap::NoteTransientObstacles(Point2 robot, Timestamp now) {
  const int free_threshold = grid_options_.free_threshold;
  for (const mapping::OccupiedVote& v : occupied_votes_) {
    const std::int64_t key = CellKey(v.cell);
    if (auto it = transient_cells_.find(key); it != transient_cells_.end()) {
      it->second.last_seen = now;
    } else if (v.vote_before >= free_threshold && FreeBehind(v.cell, robot)) {
      transient_cells_[key] = {v.cell, now};
    }
  }
}

// Whether every live-map cell from just past `cell` to kTransientBehindM beyond it, on the
// line from `from`, was seen free.
bool LiveMap::FreeBehind(mapping::CellIndex cell, Point2 from) const {
  const Point2 c = live_.CellCenter(cell);
  const double d = Distance(c, from);
  if (d < 1e-6) return false;
  const Point2 dir = (1.0 / d) * (c - from);
  const double step = 0.5 * grid_options_.resolution_m;
  const int free_threshold = grid_options_.free_threshold;
  for (double s = step; s <= kTransientBehindM + 1e-9; s += step) {
    const mapping::CellIndex b = live_.CellAt(c + s * dir);
    if (b.x == cell.x && b.y == cell.y) continue;
    if (live_.VoteAt(b) < free_threshold) return false;
  }
  return true;
}

// A static world does not put obstacles on floor the camera saw free: those are people (one
// standing in a door closes it), or a wall mapped a little off. Such a cell no frame has
// voted occupied for replanning.transient_obstacle_s becomes unknown (planned as free), and
// the path checks find the way through it again; the camera puts it back if it is still
// there. A cell seen as floor again leaves the list. Near the robot an obstacle it cannot see
// (behind it, beside the body) stays: the sweep guard and the planner's way out need it, and a
// person there is the sonar's business.
bool LiveMap::ReleaseTransientObstacles(Point2 robot, Timestamp now) {
  const double hold_s = replan_.transient_obstacle_s;
  if (hold_s <= 0 || transient_cells_.empty() || ToSeconds(now - last_transient_check_) < 1.0)
    return false;
  last_transient_check_ = now;
  const int occupied = grid_options_.occupied_threshold;
  const int free_threshold = grid_options_.free_threshold;
  int released = 0;
  for (auto it = transient_cells_.begin(); it != transient_cells_.end();) {
    const int v = live_.VoteAt(it->second.cell);
    const bool unseen = ToSeconds(now - it->second.last_seen) >= hold_s;
    if (unseen && v >= free_threshold) {  // seen as floor again
      it = transient_cells_.erase(it);
      continue;
    }
    if (unseen && v <= occupied &&
        Distance(live_.CellCenter(it->second.cell), robot) >= kForgetAllBeyondM) {
      live_.SetVote(it->second.cell, 0);
      ++released;
    }
    ++it;
  }
  return released > 0;
}

bool LiveMap::IntegrateSonar(const mapping::FramePipeline& pipeline,
                             const std::vector<double>& ranges_m, const Pose2& T_map_base) {
  if (!pipeline.votes_sonar()) return false;
  const auto ok = pipeline.IntegrateSonar(ranges_m, T_map_base, live_);
  return ok && ok->free_cells + ok->occupied_cells > 0;
}

void LiveMap::Mark(const std::vector<Point2>& points_base, const Pose2& T_map_base, Timestamp now) {
  const Timestamp expires = now + FromSeconds(replan_.sonar_obstacle_lifetime_s);
  for (Point2 p_base : points_base) marks_.push_back({T_map_base * p_base, expires});
}

std::vector<Point2> LiveMap::ActiveMarks(Timestamp now) {
  std::vector<Point2> points;
  marks_.erase(std::remove_if(marks_.begin(), marks_.end(),
                              [&](const TimedMark& o) { return o.expires <= now; }),
               marks_.end());
  points.reserve(marks_.size());
  for (const auto& o : marks_) points.push_back(o.p_map);
  return points;
}

void LiveMap::AppendObstaclesNear(const Pose2& T_map_base, double range_m,
                                  std::vector<Point2>& out) const {
  const Pose2 inv = Inverse(T_map_base);
  const Point2 c = T_map_base.translation();
  const double r = range_m;
  const mapping::CellIndex lo = live_.CellAt(c - Point2{r, r});
  const mapping::CellIndex hi = live_.CellAt(c + Point2{r, r});
  for (int y = lo.y; y <= hi.y; ++y)
    for (int x = lo.x; x <= hi.x; ++x) {
      const mapping::CellIndex cell{x, y};
      if (live_.StateAt(cell) != mapping::CellState::kOccupied) continue;
      const Point2 p = inv * live_.CellCenter(cell);
      if (Norm(p) <= r) out.push_back(p);
    }
  for (const TimedMark& o : marks_) {
    const Point2 p = inv * o.p_map;
    if (Norm(p) <= r) out.push_back(p);
  }
}

mapping::OccupancyGrid LiveMap::ComposePlanning(const mapping::OccupancyGrid* reference,
                                                const std::vector<Point2>& include, Timestamp now) {
  const mapping::OccupancyGrid live_grid = live_.ToOccupancyGrid();
  return ComposePlanningGrid(reference, live_grid, ActiveMarks(now), include,
                             replan_.planning_pad_m, grid_options_.resolution_m, 4.0);
}

mapping::OccupancyGrid LiveMap::WithMarks(Timestamp now) {
  return ComposePlanningGrid(nullptr, live_.ToOccupancyGrid(), ActiveMarks(now), {}, 0.0,
                             grid_options_.resolution_m);
}

mapping::OccupancyGrid LiveMap::Snapshot(const mapping::OccupancyGrid* reference) const {
  const mapping::OccupancyGrid live_grid = live_.ToOccupancyGrid();
  return ComposePlanningGrid(reference, live_grid, {}, {}, 0.0, grid_options_.resolution_m);
}

int LiveMap::ForgetObstacles(double beyond_m, int above_vote, Point2 robot,
                             const mapping::OccupancyGrid* reference) {
  const mapping::CellBounds b = live_.KnownBounds();
  const int occupied = grid_options_.occupied_threshold;
  int n = 0;
  for (int y = b.min_y; y < b.max_y; ++y)
    for (int x = b.min_x; x < b.max_x; ++x) {
      const mapping::CellIndex c{x, y};
      const int v = live_.VoteAt(c);
      if (v > occupied || v <= above_vote) continue;
      if (Distance(live_.CellCenter(c), robot) < beyond_m) continue;
      if (reference && reference->StateAt(live_.CellCenter(c)) != mapping::CellState::kFree)
        continue;
      live_.SetVote(c, 0);
      ++n;
    }
  return n;
}

int LiveMap::ForgetWeakestBarrier(Point2 robot, Point2 goal,
                                  const mapping::OccupancyGrid* reference, double radius_m,
                                  Timestamp now) {
  const mapping::OccupancyGrid grid = ComposePlanning(reference, {robot, goal}, now);
  const mapping::GridGeometry& g = grid.geometry();
  const std::vector<std::uint8_t> evidence = BarrierEvidence(g, reference);
  const int occupied = grid_options_.occupied_threshold;
  int n = 0;
  for (const mapping::CellIndex& gc : WeakestBarrier(g, evidence, robot, goal, radius_m)) {
    const mapping::CellIndex c = live_.CellAt(g.CellCenter(gc));
    if (live_.VoteAt(c) > occupied) continue;
    live_.SetVote(c, 0);
    forgotten_cells_.insert(CellKey(c));
    ++n;
  }
  return n;
}

// WeakestBarrier's evidence on geometry `g`: the live map's obstacle votes, 255 for the
// reference map's obstacles and for cells forgotten before that are obstacles again.
std::vector<std::uint8_t> LiveMap::BarrierEvidence(const mapping::GridGeometry& g,
                                                   const mapping::OccupancyGrid* reference) const {
  const int occupied = grid_options_.occupied_threshold;
  std::vector<std::uint8_t> evidence(static_cast<std::size_t>(g.width) * g.height, 0);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const Point2 p = g.CellCenter({x, y});
      std::uint8_t& e = evidence[static_cast<std::size_t>(y) * g.width + x];
      if (reference && reference->StateAt(p) == mapping::CellState::kOccupied) {
        e = 255;
        continue;
      }
      const mapping::CellIndex c = live_.CellAt(p);
      const int v = live_.VoteAt(c);
      if (v > occupied) continue;
      e = forgotten_cells_.count(CellKey(c)) ? 255 : static_cast<std::uint8_t>(std::min(-v, 254));
    }
  return evidence;
}

}  // namespace floornav::nav
