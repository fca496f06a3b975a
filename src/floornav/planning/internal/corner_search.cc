#include "floornav/planning/internal/corner_search.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <queue>
#include <unordered_map>

namespace floornav::planning::internal {
namespace {

// A* record of a lattice point reached by the search.
struct Rec {
  double g = std::numeric_limits<double>::infinity();
  std::int32_t parent = -1;  // record index
  std::int32_t lattice = -1;
  std::int32_t x = 0, y = 0;  // lattice coordinates
  // Cost from this corner to the goal when it sees the goal anchor (infinity otherwise).
  double goal_cost = std::numeric_limits<double>::infinity();
  bool closed = false;
};

// Refreshes `sweep` with the corners that see the goal anchor tangentially, unless it already
// holds them (a replanning robot keeps its goal: the last sweep is reused until the map
// changes where it looked).
void SweepGoal(const CornerGraph& g, const Anchor& goal, GoalSweep* sweep) {
  const std::int32_t ga = goal.lattice;
  const Point2 gc = goal.corner;
  if (sweep->lattice == ga && sweep->mask == goal.mask) return;
  *sweep = GoalSweep{};
  sweep->lattice = ga;
  sweep->mask = goal.mask;
  ScanVisible(
      g.View(), g.index, g.codes, static_cast<int>(gc.x), static_cast<int>(gc.y), goal.mask,
      [&](int x, int y) {
        const std::int32_t v = g.LatticeId(x, y);
        if (v == ga) return;
        const long dx = static_cast<long>(gc.x) - x, dy = static_cast<long>(gc.y) - y;
        if (!Tangent(g.codes[static_cast<std::size_t>(v)], dx, dy)) return;
        sweep->links.emplace_back(v, g.Cost(gc, -dx, -dy));
      },
      &sweep->box);
}

// The corners the start anchor's corner sees (any direction the anchor allows), with costs.
std::vector<std::pair<std::int32_t, double>> StartLinks(const CornerGraph& g, const Anchor& start) {
  const std::int32_t sa = start.lattice;
  const Point2 sc = start.corner;
  std::vector<std::pair<std::int32_t, double>> start_links;
  ScanVisible(
      g.View(), g.index, g.codes, static_cast<int>(sc.x), static_cast<int>(sc.y), start.mask,
      [&](int x, int y) {
        const std::int32_t v = g.LatticeId(x, y);
        if (v == sa) return;
        const long dx = x - static_cast<long>(sc.x), dy = y - static_cast<long>(sc.y);
        if (!Tangent(g.codes[static_cast<std::size_t>(v)], dx, dy)) return;
        start_links.emplace_back(v, g.Cost(sc, dx, dy));
      },
      nullptr);
  return start_links;
}

// One A* query: the records, the open list and the heuristic.
class Search {
 public:
  Search(const CornerGraph& g, const Landmarks& landmarks, const Anchor& start, const Anchor& goal,
         FlatIndex* records)
      : g_(g), landmarks_(landmarks), start_(start), goal_(goal), rec_slot_(*records) {
    recs_.reserve(1024);
    rec_slot_.Clear();
    goal_rec_ = static_cast<std::int32_t>(recs_.size());
    recs_.push_back(Rec{});
    goal_tail_ = floornav::Distance(goal.corner, goal.point);
  }

  CornerPath Run(const GoalSweep& sweep);

 private:
  using Entry = std::pair<double, std::int32_t>;

  std::int32_t RecIndex(std::int32_t lattice);
  void LandmarkGoalDistances(const std::unordered_map<std::int32_t, double>& goal_links);
  double Heuristic(std::int32_t lattice, double x, double y) const;
  void Relax(std::int32_t from, std::int32_t to_rec, double g, double hv);
  // Pushes v (record vr) reached from record `from` with cost g, when that improves it.
  void Reach(std::int32_t from, std::int32_t vr, double g);
  void ExpandStart(std::int32_t r, const std::vector<std::pair<std::int32_t, double>>& start_links);
  void ExpandCorner(std::int32_t r);
  CornerPath Path() const;

  const CornerGraph& g_;
  const Landmarks& landmarks_;
  const Anchor& start_;
  const Anchor& goal_;
  FlatIndex& rec_slot_;
  std::vector<Rec> recs_;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open_;
  std::int32_t goal_rec_ = -1;
  double goal_tail_ = 0.0;
  // Landmark distances to the goal (through the corners that see it).
  std::vector<double> landmark_goal_;
  std::int64_t expanded_ = 0;
};

std::int32_t Search::RecIndex(std::int32_t lattice) {
  if (const std::int32_t* found = rec_slot_.Find(lattice)) return *found;
  const std::int32_t slot = rec_slot_.Set(lattice, static_cast<std::int32_t>(recs_.size()));
  Rec r;
  r.lattice = lattice;
  const Point2 p = g_.LatticePoint(lattice);
  r.x = static_cast<std::int32_t>(p.x);
  r.y = static_cast<std::int32_t>(p.y);
  recs_.push_back(r);
  return slot;
}

void Search::LandmarkGoalDistances(const std::unordered_map<std::int32_t, double>& goal_links) {
  const std::int32_t ga = goal_.lattice;
  const std::size_t n_landmarks = landmarks_.source.size();
  for (std::size_t k = 0; k < n_landmarks; ++k) {
    double best = std::numeric_limits<double>::infinity();
    if (g_.codes[static_cast<std::size_t>(ga)]) best = landmarks_.At(ga, k) + goal_tail_;
    for (const auto& [v, c] : goal_links) best = std::min(best, landmarks_.At(v, k) + c);
    landmark_goal_.push_back(best);
  }
  // The landmark may also see the goal directly (a start point needs no tangency).
  const Point2 gc = goal_.corner;
  for (std::size_t k = 0; k < landmarks_.source.size(); ++k) {
    const Point2 lp = g_.LatticePoint(landmarks_.source[k]);
    if (goal_.Allows(lp - gc) && SegmentVisible(g_.View(), lp, gc)) {
      landmark_goal_[k] = std::min(landmark_goal_[k], floornav::Distance(lp, gc) + goal_tail_);
    }
  }
}

double Search::Heuristic(std::int32_t lattice, double x, double y) const {
  const Point2 gp = goal_.point;
  double best = std::hypot(x - gp.x, y - gp.y);
  for (std::size_t k = 0; k < landmark_goal_.size(); ++k) {
    const double du = landmarks_.At(lattice, k);
    if (!std::isfinite(du) || !std::isfinite(landmark_goal_[k])) continue;
    // One-sided ALT bound: landmark_goal is the true distance from the landmark to the goal,
    // du is at least the true distance to u (graph links arrive tangentially), so
    // landmark_goal - du <= dist(u, goal) (admissible and consistent); the reverse difference
    // would not be. Float storage: shave a relative 1e-6.
    best = std::max(best, (landmark_goal_[k] - du) * (1.0 - 1e-6) - 1e-6);
  }
  return best;
}

void Search::Relax(std::int32_t from, std::int32_t to_rec, double g, double hv) {
  Rec& r = recs_[static_cast<std::size_t>(to_rec)];
  if (r.closed || g >= r.g) return;
  r.g = g;
  r.parent = from;
  open_.emplace(g + hv, to_rec);
}

void Search::Reach(std::int32_t from, std::int32_t vr, double g) {
  Rec& rv = recs_[static_cast<std::size_t>(vr)];
  if (rv.closed || g >= rv.g) return;
  rv.g = g;
  rv.parent = from;
  open_.emplace(g + Heuristic(rv.lattice, rv.x, rv.y), vr);
}

CornerPath Search::Run(const GoalSweep& sweep) {
  std::unordered_map<std::int32_t, double> goal_links;
  for (const auto& [v, d] : sweep.links) goal_links[v] = d + goal_tail_;
  const std::vector<std::pair<std::int32_t, double>> start_links = StartLinks(g_, start_);
  LandmarkGoalDistances(goal_links);
  for (const auto& [v, c] : goal_links) {
    const std::int32_t vr = RecIndex(v);
    recs_[static_cast<std::size_t>(vr)].goal_cost =
        std::min(recs_[static_cast<std::size_t>(vr)].goal_cost, c);
  }
  const std::int32_t sa = start_.lattice, ga = goal_.lattice;
  const Point2 sp = start_.point, sc = start_.corner;
  const std::int32_t start_rec = RecIndex(sa);
  recs_[static_cast<std::size_t>(start_rec)].g = floornav::Distance(sp, sc);
  open_.emplace(recs_[static_cast<std::size_t>(start_rec)].g + Heuristic(sa, sc.x, sc.y),
                start_rec);
  while (!open_.empty()) {
    const auto [f, r] = open_.top();
    open_.pop();
    if (recs_[static_cast<std::size_t>(r)].closed) continue;
    recs_[static_cast<std::size_t>(r)].closed = true;
    if (r == goal_rec_) break;
    ++expanded_;
    const Rec cur = recs_[static_cast<std::size_t>(r)];
    if (cur.lattice == ga) Relax(r, goal_rec_, cur.g + goal_tail_, 0.0);
    if (std::isfinite(cur.goal_cost)) Relax(r, goal_rec_, cur.g + cur.goal_cost, 0.0);
    if (r == start_rec) {
      ExpandStart(r, start_links);
    } else {
      ExpandCorner(r);
    }
  }
  return Path();
}

// The start record: the start corner straight to the goal corner when they see each other,
// and every corner the start sees.
void Search::ExpandStart(std::int32_t r,
                         const std::vector<std::pair<std::int32_t, double>>& start_links) {
  const std::int32_t sa = start_.lattice, ga = goal_.lattice;
  const Point2 sc = start_.corner, gc = goal_.corner;
  const double gu = recs_[static_cast<std::size_t>(r)].g;
  if (sa != ga && start_.Allows(gc - sc) && goal_.Allows(sc - gc) &&
      SegmentVisible(g_.View(), sc, gc)) {
    Relax(r, goal_rec_, gu + g_.Cost(sc, gc) + goal_tail_, 0.0);
  }
  for (const auto& [v, c] : start_links) Reach(r, RecIndex(v), gu + c);
}

// Taut-path pruning: a shortest path only bends at a corner around its blocked cell: it
// leaves between its arrival direction d1 and the axis of d1's tangent quadrant towards the
// cell (see Links), so only that sector of links is swept and followed.
void Search::ExpandCorner(std::int32_t r) {
  const Rec cur = recs_[static_cast<std::size_t>(r)];
  const std::int32_t u = cur.lattice;
  const double gu = cur.g;
  const Rec& parent = recs_[static_cast<std::size_t>(cur.parent)];
  const std::int64_t d1x = cur.x - parent.x, d1y = cur.y - parent.y;
  const std::uint8_t code = g_.codes[static_cast<std::size_t>(u)];
  const int bx = CornerBx(code), by = CornerBy(code);
  int q = -1;
  if (d1x * bx >= 0 && d1y * by <= 0) {
    q = 0;
  } else if (d1x * bx <= 0 && d1y * by >= 0) {
    q = 1;
  }
  const std::int64_t ax = std::llabs(d1x), ay = std::llabs(d1y);
  if (q < 0) {
    // Not a tangent arrival (cannot happen for graph links): every turn towards the cell.
    const Point2 d1{static_cast<double>(d1x), static_cast<double>(d1y)};
    const double side = Cross(d1, Point2{0.5 * bx, 0.5 * by});
    const Links& links = g_.LinksOf(u);
    for (std::size_t i = 0; i < links.to.size(); ++i) {
      const double turn =
          Cross(d1, Point2{static_cast<double>(links.dx[i]), static_cast<double>(links.dy[i])});
      if (turn != 0.0 && (turn > 0) != (side > 0)) continue;
      Reach(r, RecIndex(links.to[i]), gu + links.cost[i]);
    }
    return;
  }
  const Links& links = q == 0 ? g_.EnsureSector(u, 0, ay, ax) : g_.EnsureSector(u, 1, ax, ay);
  for (std::size_t i = 0; i < links.to.size(); ++i) {
    const std::int64_t ex = links.dx[i], ey = links.dy[i];
    if (q == 0) {
      if (ex * bx < 0 || ey * by > 0 || std::llabs(ey) * ax > ay * std::llabs(ex)) continue;
    } else {
      if (ex * bx > 0 || ey * by < 0 || std::llabs(ex) * ay > ax * std::llabs(ey)) continue;
    }
    Reach(r, RecIndex(links.to[i]), gu + links.cost[i]);
  }
}

// The goal record's parent chain as lattice points, start point first (the goal corner is
// skipped when it is also a graph node).
CornerPath Search::Path() const {
  CornerPath out;
  out.expanded_nodes = expanded_;
  const Rec& goal = recs_[static_cast<std::size_t>(goal_rec_)];
  if (!goal.closed) return out;
  out.found = true;
  out.cost = goal.g;
  const Point2 gp = goal_.point, gc = goal_.corner;
  std::vector<Point2>& pts = out.points;
  pts.push_back(gp);
  if (!(gc == gp)) pts.push_back(gc);
  for (std::int32_t r = goal.parent; r >= 0; r = recs_[static_cast<std::size_t>(r)].parent) {
    pts.push_back(g_.LatticePoint(recs_[static_cast<std::size_t>(r)].lattice));
  }
  pts.push_back(start_.point);
  std::reverse(pts.begin(), pts.end());
  return out;
}

}  // namespace

std::vector<float> GraphDistances(const CornerGraph& g, std::int32_t source) {
  std::vector<float> dist(g.codes.size(), std::numeric_limits<float>::infinity());
  std::vector<double> exact(g.codes.size(), std::numeric_limits<double>::infinity());
  using Entry = std::pair<double, std::int32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  exact[static_cast<std::size_t>(source)] = 0.0;
  dist[static_cast<std::size_t>(source)] = 0.0f;
  // The landmark is a start point: its first link may leave in any direction (a corner's
  // own links are tangent at it, which paths starting there need not be), else the
  // distances overestimate and the ALT bound is not admissible.
  const Point2 sp = g.LatticePoint(source);
  ScanVisible(
      g.View(), g.index, g.codes, static_cast<int>(sp.x), static_cast<int>(sp.y), kAllDirections,
      [&](int x, int y) {
        const std::int32_t v = g.LatticeId(x, y);
        if (v == source) return;
        const long dx = x - static_cast<long>(sp.x), dy = y - static_cast<long>(sp.y);
        if (!Tangent(g.codes[static_cast<std::size_t>(v)], dx, dy)) return;
        const double d = g.Cost(sp, dx, dy);
        if (d < exact[static_cast<std::size_t>(v)]) {
          exact[static_cast<std::size_t>(v)] = d;
          open.emplace(d, v);
        }
      },
      nullptr);
  while (!open.empty()) {
    const auto [d, u] = open.top();
    open.pop();
    if (d > exact[static_cast<std::size_t>(u)]) continue;
    dist[static_cast<std::size_t>(u)] = static_cast<float>(d);
    const Links& links = g.LinksOf(u);
    for (std::size_t i = 0; i < links.to.size(); ++i) {
      const std::size_t v = static_cast<std::size_t>(links.to[i]);
      const double nd = d + links.cost[i];
      if (nd < exact[v]) {
        exact[v] = nd;
        open.emplace(nd, links.to[i]);
      }
    }
  }
  return dist;
}

void Landmarks::Build(const CornerGraph& g, int count) {
  std::vector<std::vector<float>> landmark_dist;
  flat.clear();
  source.clear();
  std::int32_t first = -1;
  for (std::size_t i = 0; i < g.codes.size() && first < 0; ++i) {
    if (g.codes[i]) first = static_cast<std::int32_t>(i);
  }
  if (first < 0) return;
  // Farthest-point selection: each new landmark is the corner farthest (in graph distance)
  // from the landmarks so far, among the corners they reach.
  std::vector<float> nearest = GraphDistances(g, first);
  for (int k = 0; k < count; ++k) {
    std::int32_t best = -1;
    float best_d = -1.0f;
    for (std::size_t i = 0; i < nearest.size(); ++i) {
      if (g.codes[i] && std::isfinite(nearest[i]) && nearest[i] > best_d) {
        best_d = nearest[i];
        best = static_cast<std::int32_t>(i);
      }
    }
    if (best < 0 || best_d <= 0.0f) break;
    landmark_dist.push_back(GraphDistances(g, best));
    source.push_back(best);
    const auto& d = landmark_dist.back();
    for (std::size_t i = 0; i < nearest.size(); ++i) nearest[i] = std::min(nearest[i], d[i]);
  }
  // Lattice-major, so that a heuristic evaluation reads one cache line.
  const std::size_t n = source.size();
  flat.assign(g.codes.size() * n, 0.0f);
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t i = 0; i < g.codes.size(); ++i) flat[i * n + k] = landmark_dist[k][i];
  }
}

CornerPath SearchCorners(const CornerGraph& g, const Landmarks& landmarks, const Anchor& start,
                         const Anchor& goal, GoalSweep* sweep, FlatIndex* records) {
  Search search(g, landmarks, start, goal, records);
  SweepGoal(g, goal, sweep);
  return search.Run(*sweep);
}

}  // namespace floornav::planning::internal
