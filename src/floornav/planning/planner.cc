#include "floornav/planning/planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <queue>
#include <unordered_map>

#include "floornav/planning/internal/cspace.h"
#include "floornav/planning/internal/lattice.h"

namespace floornav::planning {

using internal::CellView;
using internal::ScanBox;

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

namespace {

// The cached links of one corner. A corner's links lie in its two tangent quadrants
// Q0 = (bx, -by) and Q1 = (-bx, by) ((bx, by) points to its blocked cell). A taut path that
// arrives in direction d1 leaves between d1 and the quadrant's axis towards the blocked cell
// (A0 = (bx, 0), A1 = (0, by)), so links are swept per quadrant only as far from that axis as a
// search needed: covered[q] is the angle measure m (|dy|/|dx| in Q0, |dx|/|dy| in Q1, 0 on the
// axis) up to which quadrant q has been swept (den 0 = infinity = the whole quadrant).
struct Links {
  std::int32_t corner = -1;  // lattice id of the corner (-1: a free slot)
  std::vector<std::int32_t> to;
  std::vector<std::int32_t> dx, dy;  // to - corner, in lattice cells
  std::vector<double> cost;
  ScanBox box;
  bool started[2] = {false, false};
  std::int64_t cov_num[2] = {0, 0};
  std::int64_t cov_den[2] = {1, 1};
};

// The last goal anchor sweep: corners that see lattice point `lattice` tangentially (mask as
// the anchor's), with their distances.
struct GoalSweep {
  std::int32_t lattice = -1;
  unsigned mask = 0;
  std::vector<std::pair<std::int32_t, double>> links;
  ScanBox box;
};

struct Rec {
  double g = std::numeric_limits<double>::infinity();
  std::int32_t parent = -1;  // record index
  std::int32_t lattice = -1;
  std::int32_t x = 0, y = 0;  // lattice coordinates
  // Cost from this corner to the goal when it sees the goal anchor (infinity otherwise).
  double goal_cost = std::numeric_limits<double>::infinity();
  bool closed = false;
};

// Where a query point attaches to the lattice.
struct Anchor {
  Point2 point;               // lattice coordinates of the (possibly moved) query point
  std::int32_t lattice = -1;  // the corner it connects through
  Point2 corner;
  std::vector<std::int32_t> cells;  // free cells (row-major index) containing the point
  // At a pinch corner (two diagonal cells blocked) the point belongs to one free cell only:
  // links must leave into that cell's closed quadrant (qx, qy).
  unsigned mask = internal::kAllDirections;
  int qx = 0, qy = 0;
  bool Allows(Point2 d) const { return (qx == 0 || d.x * qx >= 0) && (qy == 0 || d.y * qy >= 0); }
};

constexpr double kLatticeEps = 1e-9;

// Open-addressing map from lattice ids (>= 0) to int32 values, linear probing, sized to the
// entries actually used (a dense array per lattice point would be tens of MB on a fine C-space).
// Clear() is O(1) (generation stamps).
class FlatIndex {
 public:
  // The value stored for key, or nullptr.
  std::int32_t* Find(std::int32_t key) {
    if (entries_.empty()) return nullptr;
    for (std::size_t i = Hash(key);; i = (i + 1) & mask_) {
      Entry& e = entries_[i];
      if (e.gen != gen_) return nullptr;
      if (e.key == key) return &e.value;
    }
  }
  // Inserts or overwrites.
  std::int32_t& Set(std::int32_t key, std::int32_t value) {
    if ((size_ + 1) * 2 > entries_.size()) Grow();
    for (std::size_t i = Hash(key);; i = (i + 1) & mask_) {
      Entry& e = entries_[i];
      if (e.gen != gen_) {
        e = {key, value, gen_};
        ++size_;
        return e.value;
      }
      if (e.key == key) {
        e.value = value;
        return e.value;
      }
    }
  }
  void Clear() {
    size_ = 0;
    if (++gen_ == 0) {  // wrapped: really clear
      std::fill(entries_.begin(), entries_.end(), Entry{});
      gen_ = 1;
    }
  }

 private:
  struct Entry {
    std::int32_t key = 0;
    std::int32_t value = 0;
    std::uint32_t gen = 0;
  };
  std::size_t Hash(std::int32_t key) const {
    return (static_cast<std::uint32_t>(key) * 2654435769u >> (32 - bits_)) & mask_;
  }
  void Grow() {
    std::vector<Entry> old;
    old.swap(entries_);
    bits_ = std::max(bits_ + 1, 10);
    entries_.assign(std::size_t{1} << bits_, Entry{});
    mask_ = entries_.size() - 1;
    const std::uint32_t old_gen = gen_;
    gen_ = 1;
    size_ = 0;
    for (const Entry& e : old) {
      if (e.gen == old_gen) Set(e.key, e.value);
    }
  }
  std::vector<Entry> entries_;
  std::size_t size_ = 0, mask_ = 0;
  int bits_ = 9;
  std::uint32_t gen_ = 1;
};

}  // namespace

struct VisibilityPlanner::Impl {
  PlannerOptions options;
  internal::CSpaceParams params;
  bool has_map = false;
  mapping::OccupancyGrid raw;
  CSpaceGrid cs;
  double cell_m = 1.0;
  double unknown_extra = 0.0;  // unknown_cost - 1 when unknown cells are free, else 0
  int W = 0, H = 0;            // C-space cells
  std::vector<std::uint8_t> codes;
  std::int64_t node_count = 0;

  mutable std::mutex mu;
  mutable FlatIndex slot_of;  // corner lattice id -> slots index (-1: dropped)
  mutable std::vector<Links> slots;
  mutable std::vector<std::int32_t> free_slots;
  mutable std::int64_t link_count = 0;
  internal::LatticeIndex index;  // blocked runs per row, corner candidates per lattice row
  // 4-connected components of free cells, per free run ("gap" between blocked runs): row cy
  // has Runs(cy).size() + 1 gaps (some empty), the first at gap_off[cy].
  mutable std::vector<std::int32_t> gap_off;
  mutable std::vector<std::int32_t> gap_label;
  mutable bool labels_dirty = true;
  mutable std::int64_t scans_this_query = 0;
  // ALT: graph distances from each landmark corner, per lattice point (inf when unreachable).
  // landmark_flat[lattice * landmark_source.size() + k]: graph distance from landmark k.
  std::vector<float> landmark_flat;
  std::vector<std::int32_t> landmark_source;
  mutable GoalSweep goal_sweep;
  // Per-query A* record of each lattice point reached.
  mutable FlatIndex rec_slot;

  // Dijkstra over the full graph (every link computed) from one corner.
  std::vector<float> GraphDistances(std::int32_t source) const {
    std::vector<float> dist(codes.size(), std::numeric_limits<float>::infinity());
    std::vector<double> exact(codes.size(), std::numeric_limits<double>::infinity());
    using Entry = std::pair<double, std::int32_t>;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
    exact[static_cast<std::size_t>(source)] = 0.0;
    dist[static_cast<std::size_t>(source)] = 0.0f;
    // The landmark is a start point: its first link may leave in any direction (a corner's
    // own links are tangent at it, which paths starting there need not be), else the
    // distances overestimate and the ALT bound is not admissible.
    const Point2 sp = LatticePoint(source);
    internal::ScanVisible(
        View(), index, codes, static_cast<int>(sp.x), static_cast<int>(sp.y),
        internal::kAllDirections,
        [&](int x, int y) {
          const std::int32_t v = LatticeId(x, y);
          if (v == source) return;
          const long dx = x - static_cast<long>(sp.x), dy = y - static_cast<long>(sp.y);
          if (!internal::Tangent(codes[static_cast<std::size_t>(v)], dx, dy)) return;
          const double d = Cost(sp, dx, dy);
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
      const Links& links = LinksOf(u);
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

  void BuildLandmarks(int count) {
    std::vector<std::vector<float>> landmark_dist;
    landmark_flat.clear();
    landmark_source.clear();
    std::int32_t first = -1;
    for (std::size_t i = 0; i < codes.size() && first < 0; ++i) {
      if (codes[i]) first = static_cast<std::int32_t>(i);
    }
    if (first < 0) return;
    // Farthest-point selection: each new landmark is the corner farthest (in graph distance)
    // from the landmarks so far, among the corners they reach.
    std::vector<float> nearest = GraphDistances(first);
    for (int k = 0; k < count; ++k) {
      std::int32_t best = -1;
      float best_d = -1.0f;
      for (std::size_t i = 0; i < nearest.size(); ++i) {
        if (codes[i] && std::isfinite(nearest[i]) && nearest[i] > best_d) {
          best_d = nearest[i];
          best = static_cast<std::int32_t>(i);
        }
      }
      if (best < 0 || best_d <= 0.0f) break;
      landmark_dist.push_back(GraphDistances(best));
      landmark_source.push_back(best);
      const auto& d = landmark_dist.back();
      for (std::size_t i = 0; i < nearest.size(); ++i) nearest[i] = std::min(nearest[i], d[i]);
    }
    // Lattice-major, so that a heuristic evaluation reads one cache line.
    const std::size_t n = landmark_source.size();
    landmark_flat.assign(codes.size() * n, 0.0f);
    for (std::size_t k = 0; k < n; ++k) {
      for (std::size_t i = 0; i < codes.size(); ++i) landmark_flat[i * n + k] = landmark_dist[k][i];
    }
  }

  CellView View() const { return CellView(cs.blocked.data, W, H, cs.blocked.step[0]); }
  std::size_t Stride() const { return static_cast<std::size_t>(W) + 1; }
  std::int32_t LatticeId(int x, int y) const {
    return static_cast<std::int32_t>(static_cast<std::size_t>(y) * Stride() +
                                     static_cast<std::size_t>(x));
  }
  Point2 LatticePoint(std::int32_t id) const {
    return {static_cast<double>(id % static_cast<std::int32_t>(Stride())),
            static_cast<double>(id / static_cast<std::int32_t>(Stride()))};
  }
  // Map frame to lattice coordinates; values within 1e-7 cells of a grid line snap onto it, so
  // waypoints that went through the map frame land back on their corners.
  Point2 ToLattice(Point2 p_map) const {
    Point2 p = (p_map - cs.geometry.origin) / cell_m;
    if (std::abs(p.x - std::round(p.x)) < 1e-7) p.x = std::round(p.x);
    if (std::abs(p.y - std::round(p.y)) < 1e-7) p.y = std::round(p.y);
    return p;
  }
  Point2 ToMap(Point2 p_lattice) const { return cs.geometry.origin + p_lattice * cell_m; }

  // Cost of the segment a-b (lattice coordinates): its length, plus (unknown_cost - 1) times
  // the part of it over unknown map cells (sampled every half map cell).
  double Cost(Point2 a, Point2 b) const {
    const double length = Distance(a, b);
    if (unknown_extra <= 0.0 || length <= 0.0) return length;
    const int k = params.subcells;
    const int n = std::max(1, static_cast<int>(std::ceil(2.0 * length / k)));
    int unknown = 0;
    for (int i = 0; i < n; ++i) {
      const Point2 p = a + ((i + 0.5) / n) * (b - a);
      const int x = static_cast<int>(std::floor(p.x / k)),
                y = static_cast<int>(std::floor(p.y / k));
      if (x >= 0 && y >= 0 && x < raw.width() && y < raw.height() &&
          raw.at(x, y) == mapping::CellState::kUnknown)
        ++unknown;
    }
    return length * (1.0 + unknown_extra * unknown / n);
  }
  double Cost(Point2 a, long dx, long dy) const {
    return Cost(a, a + Point2{static_cast<double>(dx), static_cast<double>(dy)});
  }
  bool CellBlocked(int cx, int cy) const { return View().Blocked(cx, cy); }

  // After the C-space cells of rows [cy0, cy1] changed: the index and the corner codes there.
  void RefreshRows(int cy0, int cy1) {
    cy0 = std::max(cy0, 0);
    cy1 = std::min(cy1, H - 1);
    for (int ly = cy0; ly <= cy1 + 1; ++ly) {
      for (const auto& p : index.Points(ly)) {
        auto& c = codes[static_cast<std::size_t>(ly) * Stride() + static_cast<std::size_t>(p.x)];
        node_count -= c != 0;
        c = 0;
      }
    }
    index.UpdateRows(View(), cy0, cy1);
    SetCodes(cy0, cy1 + 1);
  }
  void SetCodes(int ly0, int ly1) {
    for (int ly = ly0; ly <= ly1; ++ly) {
      for (const auto& p : index.Points(ly)) {
        codes[static_cast<std::size_t>(ly) * Stride() + static_cast<std::size_t>(p.x)] = p.code;
        node_count += p.code != 0;
      }
    }
  }

  void DropSlot(std::int32_t lattice) const {
    std::int32_t* found = slot_of.Find(lattice);
    if (found == nullptr || *found < 0) return;
    const std::int32_t s = *found;
    link_count -= static_cast<std::int64_t>(slots[static_cast<std::size_t>(s)].to.size());
    slots[static_cast<std::size_t>(s)] = Links{};
    free_slots.push_back(s);
    *found = -1;
  }

  void ClearLinks() const {
    slot_of.Clear();
    goal_sweep = GoalSweep{};
    slots.clear();
    free_slots.clear();
    link_count = 0;
  }

  Links& SlotFor(std::int32_t u) const {
    if (const std::int32_t* existing = slot_of.Find(u); existing != nullptr && *existing >= 0) {
      return slots[static_cast<std::size_t>(*existing)];
    }
    std::int32_t s = -1;
    if (!free_slots.empty()) {
      s = free_slots.back();
      free_slots.pop_back();
      slots[static_cast<std::size_t>(s)] = Links{};
    } else {
      s = static_cast<std::int32_t>(slots.size());
      slots.emplace_back();
    }
    slot_of.Set(u, s);
    slots[static_cast<std::size_t>(s)].corner = u;
    return slots[static_cast<std::size_t>(s)];
  }

  // Links of corner u in tangent quadrant q with angle measure from the axis up to num/den
  // (see Links), computing the part not swept yet.
  const Links& EnsureSector(std::int32_t u, int q, std::int64_t num, std::int64_t den) const {
    if (den == 0) num = 1;
    Links& links = SlotFor(u);
    const std::size_t qi = static_cast<std::size_t>(q);
    auto less = [](std::int64_t an, std::int64_t ad, std::int64_t bn, std::int64_t bd) {
      return an * bd < bn * ad;
    };
    if (links.started[qi] && !less(links.cov_num[qi], links.cov_den[qi], num, den)) return links;
    const std::uint8_t code = codes[static_cast<std::size_t>(u)];
    const Point2 p = LatticePoint(u);
    const int ux = static_cast<int>(p.x), uy = static_cast<int>(p.y);
    const int bx = internal::CornerBx(code), by = internal::CornerBy(code);
    // Sweep m in (covered, num/den] (or [0, num/den] the first time). In Q0 the local slope
    // |dx|/|dy| is 1/m, in Q1 it is m.
    const bool started = links.started[qi];
    const std::int64_t lo_n = started ? links.cov_num[qi] : 0;
    const std::int64_t lo_d = started ? links.cov_den[qi] : 1;
    internal::SlopeBound lo, hi;
    int qx, qy;
    if (q == 0) {
      qx = bx;
      qy = -by;
      lo = {den, num, false};
      hi = {lo_d, lo_n, started};
    } else {
      qx = -bx;
      qy = by;
      lo = {lo_n, lo_d, started};
      hi = {num, den, false};
    }
    std::size_t before = links.to.size();
    internal::ScanSector(
        View(), index, codes, ux, uy, qx, qy, lo, hi,
        [&](int x, int y) {
          const std::int32_t v = LatticeId(x, y);
          if (v == u) return;
          const long dx = x - ux, dy = y - uy;
          if (!internal::Tangent(codes[static_cast<std::size_t>(v)], dx, dy)) return;
          links.to.push_back(v);
          links.dx.push_back(static_cast<std::int32_t>(dx));
          links.dy.push_back(static_cast<std::int32_t>(dy));
          links.cost.push_back(Cost(p, dx, dy));
        },
        &links.box);
    ++scans_this_query;
    link_count += static_cast<std::int64_t>(links.to.size() - before);
    links.started[qi] = true;
    links.cov_num[qi] = num;
    links.cov_den[qi] = den;
    return links;
  }

  // Every link of corner u (both tangent quadrants whole).
  const Links& LinksOf(std::int32_t u) const {
    EnsureSector(u, 0, 1, 0);
    return EnsureSector(u, 1, 1, 0);
  }

  void ComputeLabels() const {
    if (!labels_dirty) return;
    gap_off.assign(static_cast<std::size_t>(H) + 1, 0);
    for (int cy = 0; cy < H; ++cy) {
      gap_off[static_cast<std::size_t>(cy) + 1] = gap_off[static_cast<std::size_t>(cy)] +
                                                  static_cast<std::int32_t>(index.Runs(cy).size()) +
                                                  1;
    }
    std::vector<std::int32_t> parent(static_cast<std::size_t>(gap_off.back()));
    for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<std::int32_t>(i);
    auto find = [&](std::int32_t a) {
      while (parent[static_cast<std::size_t>(a)] != a) {
        a = parent[static_cast<std::size_t>(a)] =
            parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(a)])];
      }
      return a;
    };
    // Gap g of a row with runs r: [g == 0 ? 0 : r[g-1].e, g == n ? W : r[g].s).
    auto gap = [&](const std::vector<internal::Run>& r, std::size_t g) {
      return std::pair<int, int>{g == 0 ? 0 : r[g - 1].e, g == r.size() ? W : r[g].s};
    };
    for (int cy = 1; cy < H; ++cy) {
      const auto& a = index.Runs(cy - 1);
      const auto& b = index.Runs(cy);
      std::size_t i = 0, j = 0;
      while (i <= a.size() && j <= b.size()) {
        const auto [a0, a1] = gap(a, i);
        const auto [b0, b1] = gap(b, j);
        if (a0 < a1 && b0 < b1 && a0 < b1 && b0 < a1) {
          const std::int32_t ra =
              find(gap_off[static_cast<std::size_t>(cy) - 1] + static_cast<std::int32_t>(i));
          const std::int32_t rb =
              find(gap_off[static_cast<std::size_t>(cy)] + static_cast<std::int32_t>(j));
          if (ra != rb) parent[static_cast<std::size_t>(std::max(ra, rb))] = std::min(ra, rb);
        }
        if (a1 < b1) {
          ++i;
        } else {
          ++j;
        }
      }
    }
    gap_label.resize(parent.size());
    for (std::size_t g = 0; g < parent.size(); ++g) {
      gap_label[g] = find(static_cast<std::int32_t>(g));
    }
    labels_dirty = false;
  }
  // The component label of free cell (cx, cy).
  std::int32_t LabelAt(int cx, int cy) const {
    const auto& r = index.Runs(cy);
    const auto g = std::partition_point(r.begin(), r.end(),
                                        [&](const internal::Run& run) { return run.e <= cx; }) -
                   r.begin();
    return gap_label[static_cast<std::size_t>(gap_off[static_cast<std::size_t>(cy)] + g)];
  }

  // Free cells whose closed square contains p (lattice coordinates).
  std::vector<std::int32_t> FreeCellsAt(Point2 p) const {
    std::vector<std::int32_t> out;
    const int fx = static_cast<int>(std::floor(p.x)), fy = static_cast<int>(std::floor(p.y));
    const bool on_x = std::abs(p.x - std::round(p.x)) < kLatticeEps;
    const bool on_y = std::abs(p.y - std::round(p.y)) < kLatticeEps;
    const int rx = static_cast<int>(std::round(p.x)), ry = static_cast<int>(std::round(p.y));
    std::vector<int> xs = on_x ? std::vector<int>{rx - 1, rx} : std::vector<int>{fx};
    std::vector<int> ys = on_y ? std::vector<int>{ry - 1, ry} : std::vector<int>{fy};
    for (int cy : ys) {
      for (int cx : xs) {
        if (!CellBlocked(cx, cy)) out.push_back(cy * W + cx);
      }
    }
    return out;
  }

  std::optional<Anchor> MakeAnchor(Point2 p) const {
    Anchor a;
    a.point = p;
    a.cells = FreeCellsAt(p);
    if (a.cells.empty()) return std::nullopt;
    const bool on_x = std::abs(p.x - std::round(p.x)) < kLatticeEps;
    const bool on_y = std::abs(p.y - std::round(p.y)) < kLatticeEps;
    if (on_x && on_y) {
      a.point = {std::round(p.x), std::round(p.y)};
      a.corner = a.point;
      const int X = static_cast<int>(a.point.x), Y = static_cast<int>(a.point.y);
      const bool ll = CellBlocked(X - 1, Y - 1), lr = CellBlocked(X, Y - 1);
      const bool ul = CellBlocked(X - 1, Y), ur = CellBlocked(X, Y);
      if ((ll && ur && !lr && !ul) || (lr && ul && !ll && !ur)) {
        // Pinch: the point belongs to the free cell below-right (the Moving AI convention: a
        // query point is the top-left corner of its cell), else the one below-left.
        const bool use_lr = !lr;
        a.qx = use_lr ? 1 : -1;
        a.qy = -1;
        a.cells = {(Y - 1) * W + (use_lr ? X : X - 1)};
        const unsigned quadrant = (a.qx < 0 ? 1u : 0u) + 2u;
        a.mask = (1u << quadrant) | (1u << (4 + (a.qx > 0 ? 0 : 1))) | (1u << (4 + 3));
      }
    } else {
      const int c = a.cells.front();
      const int cx = c % W, cy = c / W;
      a.corner = {p.x - cx < 0.5 ? double(cx) : double(cx + 1),
                  p.y - cy < 0.5 ? double(cy) : double(cy + 1)};
    }
    a.lattice = LatticeId(static_cast<int>(a.corner.x), static_cast<int>(a.corner.y));
    return a;
  }

  // Nearest point of a free cell to p (lattice coordinates) within max_cells, if any; when
  // `allowed_labels` is given, only cells with one of those labels.
  std::optional<Point2> NearestFreePoint(Point2 p, double max_cells,
                                         const std::vector<std::int32_t>* allowed) const {
    int x0 = 0, y0 = 0, x1 = W - 1, y1 = H - 1;
    if (std::isfinite(max_cells)) {
      const int r = static_cast<int>(std::ceil(max_cells)) + 1;
      x0 = std::max(0, static_cast<int>(std::floor(p.x)) - r);
      y0 = std::max(0, static_cast<int>(std::floor(p.y)) - r);
      x1 = std::min(W - 1, static_cast<int>(std::floor(p.x)) + r);
      y1 = std::min(H - 1, static_cast<int>(std::floor(p.y)) + r);
    }
    double best = std::numeric_limits<double>::infinity();
    std::optional<Point2> best_point;
    const CellView view = View();
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        if (view.Blocked(x, y)) continue;
        if (allowed) {
          const std::int32_t l = LabelAt(x, y);
          if (std::find(allowed->begin(), allowed->end(), l) == allowed->end()) continue;
        }
        // Stay a hair inside the cell so the point is unambiguously in it.
        const Point2 q{std::clamp(p.x, x + 1e-7, x + 1 - 1e-7),
                       std::clamp(p.y, y + 1e-7, y + 1 - 1e-7)};
        const double d = Distance(p, q);
        if (d < best) {
          best = d;
          best_point = q;
        }
      }
    }
    if (!best_point || best > max_cells + 1e-7) return std::nullopt;
    return best_point;
  }

  std::vector<std::int32_t> LabelsOf(const Anchor& a) const {
    std::vector<std::int32_t> out;
    for (std::int32_t c : a.cells) out.push_back(LabelAt(c % W, c / W));
    return out;
  }

  void Build(const mapping::OccupancyGrid& grid) {
    raw = grid;
    const int k = options.exact ? 1 : options.cspace_subcells;
    cell_m = grid.resolution_m() / k;
    W = grid.width() * k;
    H = grid.height() * k;
    params.subcells = k;
    params.exact = options.exact;
    params.unknown_blocked = options.unknown == "obstacle";
    unknown_extra = params.unknown_blocked || options.exact ? 0.0 : options.unknown_cost - 1.0;
    params.grow_cells =
        options.exact ? 0.0 : (options.robot_width_m / 2 + options.safety_margin_m) / cell_m;
    params.smoothing_passes =
        options.exact ? 0 : static_cast<int>(std::lround(options.smoothing_m / cell_m));
    cs.geometry = grid.geometry();
    cs.geometry.width = W;
    cs.geometry.height = H;
    cs.geometry.resolution_m = cell_m;
    cs.blocked = cv::Mat::zeros(H, W, CV_8UC1);
    internal::ComputeCSpace(raw, params, cv::Rect(0, 0, W, H), cs.blocked);
    codes.assign(Stride() * (static_cast<std::size_t>(H) + 1), 0);
    node_count = 0;
    index.Build(View());
    SetCodes(0, H);
    ClearLinks();
    labels_dirty = true;
    has_map = true;
    landmark_flat.clear();
    landmark_source.clear();
    if (options.precompute_graph || options.landmarks > 0) {
      for (std::size_t i = 0; i < codes.size(); ++i) {
        if (codes[i]) LinksOf(static_cast<std::int32_t>(i));
      }
    }
    if (options.landmarks > 0) BuildLandmarks(options.landmarks);
  }
};

VisibilityPlanner::VisibilityPlanner(PlannerOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
}
VisibilityPlanner::~VisibilityPlanner() = default;
VisibilityPlanner::VisibilityPlanner(VisibilityPlanner&&) noexcept = default;
VisibilityPlanner& VisibilityPlanner::operator=(VisibilityPlanner&&) noexcept = default;

const PlannerOptions& VisibilityPlanner::options() const { return impl_->options; }
bool VisibilityPlanner::HasMap() const { return impl_->has_map; }
const CSpaceGrid& VisibilityPlanner::CSpace() const { return impl_->cs; }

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
  const auto& g0 = m.raw.geometry();
  const auto& g1 = grid.geometry();
  if (!m.has_map || g0.width != g1.width || g0.height != g1.height ||
      g0.resolution_m != g1.resolution_m || !(g0.origin == g1.origin)) {
    return SetMap(grid);
  }
  std::lock_guard lock(m.mu);
  // Bounding box of the changed raw cells.
  int x0 = g1.width, y0 = g1.height, x1 = -1, y1 = -1;
  const auto& a = m.raw.cells();
  const auto& b = grid.cells();
  for (int y = 0; y < g1.height; ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * g1.width;
    if (std::equal(a.begin() + row, a.begin() + row + g1.width, b.begin() + row)) continue;
    for (int x = 0; x < g1.width; ++x) {
      if (a[row + x] != b[row + x]) {
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
      }
    }
  }
  if (x1 < 0) return {};
  m.raw = grid;
  const int k = m.params.subcells;
  const int infl = internal::CSpaceInfluence(m.params);
  cv::Rect rect(x0 * k - infl, y0 * k - infl, (x1 - x0 + 1) * k + 2 * infl,
                (y1 - y0 + 1) * k + 2 * infl);
  rect &= cv::Rect(0, 0, m.W, m.H);
  internal::ComputeCSpace(m.raw, m.params, rect, m.cs.blocked);
  m.RefreshRows(rect.y, rect.y + rect.height - 1);
  // Drop the cached links that looked at the changed area, and those of vanished corners.
  const int rx0 = rect.x - 2, ry0 = rect.y - 2, rx1 = rect.x + rect.width + 1,
            ry1 = rect.y + rect.height + 1;
  std::vector<std::int32_t> drop;
  for (const Links& links : m.slots) {
    const std::int32_t corner = links.corner;
    if (corner < 0) continue;
    const ScanBox& box = links.box;
    const bool touches = !(box.x1 < rx0 || box.x0 > rx1 || box.y1 < ry0 || box.y0 > ry1);
    if (touches || m.codes[static_cast<std::size_t>(corner)] == 0) drop.push_back(corner);
  }
  for (std::int32_t corner : drop) m.DropSlot(corner);
  m.goal_sweep = GoalSweep{};
  m.labels_dirty = true;
  m.landmark_flat.clear();
  m.landmark_source.clear();
  return {};
}

bool VisibilityPlanner::IsSegmentFree(Point2 a_map, Point2 b_map) const {
  const Impl& m = *impl_;
  if (!m.has_map || !IsFinite(a_map) || !IsFinite(b_map)) return false;
  const Point2 a = m.ToLattice(a_map), b = m.ToLattice(b_map);
  auto inside = [&](Point2 p) { return p.x >= 0 && p.y >= 0 && p.x <= m.W && p.y <= m.H; };
  if (!inside(a) || !inside(b)) return false;
  return internal::SegmentVisible(m.View(), a, b);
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
  for (std::size_t i = 0; i < m.codes.size(); ++i) {
    if (m.codes[i]) out.push_back(m.ToMap(m.LatticePoint(static_cast<std::int32_t>(i))));
  }
  return out;
}

std::vector<std::pair<Point2, Point2>> VisibilityPlanner::GraphLinks() const {
  const Impl& m = *impl_;
  std::lock_guard lock(m.mu);
  std::vector<std::pair<Point2, Point2>> out;
  for (const Links& links : m.slots) {
    const std::int32_t corner = links.corner;
    if (corner < 0) continue;
    const Point2 a = m.ToMap(m.LatticePoint(corner));
    for (std::int32_t v : links.to) {
      if (v > corner) out.emplace_back(a, m.ToMap(m.LatticePoint(v)));
    }
  }
  return out;
}

PlanStats VisibilityPlanner::Stats() const {
  const Impl& m = *impl_;
  std::lock_guard lock(m.mu);
  PlanStats s;
  s.graph_nodes = m.node_count;
  s.graph_links = m.link_count;
  return s;
}

Expected<PlanResult> VisibilityPlanner::Plan(Point2 start_map, Point2 goal_map) const {
  const Impl& m = *impl_;
  if (!IsFinite(start_map) || !IsFinite(goal_map)) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "planning: start ({}, {}) or goal ({}, {}) "
                     "is not a finite number",
                     start_map.x, start_map.y, goal_map.x, goal_map.y);
  }
  if (!m.has_map) return MakeError(ErrorCode::kInvalidArgument, "planning: no map set");
  std::lock_guard lock(m.mu);
  m.scans_this_query = 0;
  const Point2 s_lat = m.ToLattice(start_map), g_lat = m.ToLattice(goal_map);
  auto inside = [&](Point2 p) { return p.x >= 0 && p.y >= 0 && p.x <= m.W && p.y <= m.H; };
  const auto& geo = m.cs.geometry;
  if (!inside(s_lat)) {
    return MakeError(ErrorCode::kOutOfMap,
                     "planning: start ({:.3f}, {:.3f}) is outside the map [{:.3f}, {:.3f}] x "
                     "[{:.3f}, {:.3f}]",
                     start_map.x, start_map.y, geo.origin.x, geo.origin.x + geo.width_m(),
                     geo.origin.y, geo.origin.y + geo.height_m());
  }
  if (!inside(g_lat)) {
    return MakeError(ErrorCode::kOutOfMap,
                     "planning: goal ({:.3f}, {:.3f}) is outside the map [{:.3f}, {:.3f}] x "
                     "[{:.3f}, {:.3f}]",
                     goal_map.x, goal_map.y, geo.origin.x, geo.origin.x + geo.width_m(),
                     geo.origin.y, geo.origin.y + geo.height_m());
  }
  m.ComputeLabels();
  PlanResult result;
  result.stats.graph_nodes = m.node_count;

  // Start: escape from the grown zone when needed.
  std::optional<Anchor> start = m.MakeAnchor(s_lat);
  if (!start) {
    const auto escaped = m.NearestFreePoint(s_lat, m.options.max_escape_m / m.cell_m, nullptr);
    if (escaped) start = m.MakeAnchor(*escaped);
    if (!start) {
      return MakeError(ErrorCode::kStartBlocked,
                       "planning: start ({:.3f}, {:.3f}) is inside a grown obstacle with no free "
                       "point within {} m (robot_width_m {} may be wider than the free space)",
                       start_map.x, start_map.y, m.options.max_escape_m, m.options.robot_width_m);
    }
    result.start_escaped = true;
  }
  const std::vector<std::int32_t> start_labels = m.LabelsOf(*start);
  std::optional<Anchor> goal = m.MakeAnchor(g_lat);
  if (!goal) {
    if (m.options.goal_in_obstacle == "reject") {
      return MakeError(ErrorCode::kGoalBlocked,
                       "planning: goal ({:.3f}, {:.3f}) is inside a grown obstacle", goal_map.x,
                       goal_map.y);
    }
    const auto moved =
        m.NearestFreePoint(g_lat, std::numeric_limits<double>::infinity(), &start_labels);
    if (moved) goal = m.MakeAnchor(*moved);
    if (!goal) {
      return MakeError(ErrorCode::kGoalBlocked,
                       "planning: goal ({:.3f}, {:.3f}) is inside a grown obstacle and no point "
                       "reachable from the start exists",
                       goal_map.x, goal_map.y);
    }
    result.goal_moved = true;
  }
  result.start_used = result.start_escaped ? m.ToMap(start->point) : start_map;
  result.goal_used = result.goal_moved ? m.ToMap(goal->point) : goal_map;
  {
    const std::vector<std::int32_t> goal_labels = m.LabelsOf(*goal);
    bool connected = false;
    for (auto l : goal_labels) {
      connected |= std::find(start_labels.begin(), start_labels.end(), l) != start_labels.end();
    }
    if (!connected) {
      return MakeError(ErrorCode::kNoPath,
                       "planning: no path from ({:.3f}, {:.3f}) to ({:.3f}, {:.3f}): they lie in "
                       "separate free regions of the C-space",
                       result.start_used.x, result.start_used.y, result.goal_used.x,
                       result.goal_used.y);
    }
  }
  const Point2 sp = start->point, gp = goal->point;
  const CellView view = m.View();
  auto finish = [&](std::vector<Point2> lattice_points) -> Expected<PlanResult> {
    // Drop repeated points, then the anchor corners when the query point sees past them.
    std::vector<Point2> pts;
    for (const Point2& p : lattice_points) {
      if (pts.empty() || !(pts.back() == p)) pts.push_back(p);
    }
    if (pts.size() > 2 && start->Allows(pts[2] - pts[0]) &&
        internal::SegmentVisible(view, pts[0], pts[2])) {
      pts.erase(pts.begin() + 1);
    }
    if (pts.size() > 2 && goal->Allows(pts[pts.size() - 3] - pts.back()) &&
        internal::SegmentVisible(view, pts[pts.size() - 3], pts.back())) {
      pts.erase(pts.end() - 2);
    }
    result.path.waypoints.clear();
    for (const Point2& p : pts) result.path.waypoints.push_back(m.ToMap(p));
    result.path.waypoints.front() = result.start_used;
    if (result.path.waypoints.size() > 1) result.path.waypoints.back() = result.goal_used;
    result.path.length_m = Length(result.path.waypoints);
    result.stats.graph_links = m.link_count;
    result.stats.nodes_scanned = m.scans_this_query;
    return result;
  };
  if (Distance(sp, gp) < 1e-12) return finish({sp});
  // The straight line when the start sees the goal; with unknown_cost it competes with the
  // graph's routes below.
  const bool direct =
      start->Allows(gp - sp) && goal->Allows(sp - gp) && internal::SegmentVisible(view, sp, gp);
  if (direct && m.unknown_extra <= 0.0) return finish({sp, gp});

  // A* over the corners; the start anchor sees every direction, the goal is reached through
  // the corners that see the goal anchor.
  std::vector<Rec> recs;
  recs.reserve(1024);
  m.rec_slot.Clear();
  auto rec_index = [&](std::int32_t lattice) -> std::int32_t {
    if (const std::int32_t* found = m.rec_slot.Find(lattice)) return *found;
    const std::int32_t slot = m.rec_slot.Set(lattice, static_cast<std::int32_t>(recs.size()));
    {
      Rec r;
      r.lattice = lattice;
      const Point2 p = m.LatticePoint(lattice);
      r.x = static_cast<std::int32_t>(p.x);
      r.y = static_cast<std::int32_t>(p.y);
      recs.push_back(r);
    }
    return slot;
  };
  const std::int32_t goal_rec = static_cast<std::int32_t>(recs.size());
  recs.push_back(Rec{});

  const std::int32_t sa = start->lattice, ga = goal->lattice;
  const Point2 sc = start->corner, gc = goal->corner;
  const double goal_tail = Distance(gc, gp);
  // The goal anchor's links (a replanning robot keeps its goal: the last sweep is reused until
  // the map changes where it looked).
  if (m.goal_sweep.lattice != ga || m.goal_sweep.mask != goal->mask) {
    m.goal_sweep = GoalSweep{};
    m.goal_sweep.lattice = ga;
    m.goal_sweep.mask = goal->mask;
    internal::ScanVisible(
        view, m.index, m.codes, static_cast<int>(gc.x), static_cast<int>(gc.y), goal->mask,
        [&](int x, int y) {
          const std::int32_t v = m.LatticeId(x, y);
          if (v == ga) return;
          const long dx = static_cast<long>(gc.x) - x, dy = static_cast<long>(gc.y) - y;
          if (!internal::Tangent(m.codes[static_cast<std::size_t>(v)], dx, dy)) return;
          m.goal_sweep.links.emplace_back(v, m.Cost(gc, -dx, -dy));
        },
        &m.goal_sweep.box);
  }
  std::unordered_map<std::int32_t, double> goal_links;
  for (const auto& [v, d] : m.goal_sweep.links) goal_links[v] = d + goal_tail;
  std::vector<std::pair<std::int32_t, double>> start_links;
  internal::ScanVisible(
      view, m.index, m.codes, static_cast<int>(sc.x), static_cast<int>(sc.y), start->mask,
      [&](int x, int y) {
        const std::int32_t v = m.LatticeId(x, y);
        if (v == sa) return;
        const long dx = x - static_cast<long>(sc.x), dy = y - static_cast<long>(sc.y);
        if (!internal::Tangent(m.codes[static_cast<std::size_t>(v)], dx, dy)) return;
        start_links.emplace_back(v, m.Cost(sc, dx, dy));
      },
      nullptr);

  using Entry = std::pair<double, std::int32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  // Landmark distances to the goal (through the corners that see it).
  std::vector<double> landmark_goal;
  const std::size_t n_landmarks = m.landmark_source.size();
  auto landmark_d = [&](std::int32_t lattice, std::size_t k) {
    return m.landmark_flat[static_cast<std::size_t>(lattice) * n_landmarks + k];
  };
  for (std::size_t k = 0; k < n_landmarks; ++k) {
    double best = std::numeric_limits<double>::infinity();
    if (m.codes[static_cast<std::size_t>(ga)]) best = landmark_d(ga, k) + goal_tail;
    for (const auto& [v, c] : goal_links) best = std::min(best, landmark_d(v, k) + c);
    landmark_goal.push_back(best);
  }
  // The landmark may also see the goal directly (a start point needs no tangency).
  for (std::size_t k = 0; k < m.landmark_source.size(); ++k) {
    const Point2 lp = m.LatticePoint(m.landmark_source[k]);
    if (goal->Allows(lp - gc) && internal::SegmentVisible(view, lp, gc)) {
      landmark_goal[k] = std::min(landmark_goal[k], Distance(lp, gc) + goal_tail);
    }
  }
  auto h = [&](std::int32_t lattice, double x, double y) {
    double best = std::hypot(x - gp.x, y - gp.y);
    for (std::size_t k = 0; k < landmark_goal.size(); ++k) {
      const double du = landmark_d(lattice, k);
      if (!std::isfinite(du) || !std::isfinite(landmark_goal[k])) continue;
      // One-sided ALT bound: landmark_goal is the true distance from the landmark to the goal,
      // du is at least the true distance to u (graph links arrive tangentially), so
      // landmark_goal - du <= dist(u, goal) (admissible and consistent); the reverse difference
      // would not be. Float storage: shave a relative 1e-6.
      best = std::max(best, (landmark_goal[k] - du) * (1.0 - 1e-6) - 1e-6);
    }
    return best;
  };
  auto relax = [&](std::int32_t from, std::int32_t to_rec, double g, double hv) {
    Rec& r = recs[static_cast<std::size_t>(to_rec)];
    if (r.closed || g >= r.g) return;
    r.g = g;
    r.parent = from;
    open.emplace(g + hv, to_rec);
  };
  // Push v (record vr) reached from record `from` with cost g, when that improves it.
  auto reach = [&](std::int32_t from, std::int32_t vr, double g) {
    Rec& rv = recs[static_cast<std::size_t>(vr)];
    if (rv.closed || g >= rv.g) return;
    rv.g = g;
    rv.parent = from;
    open.emplace(g + h(rv.lattice, rv.x, rv.y), vr);
  };
  for (const auto& [v, c] : goal_links) {
    const std::int32_t vr = rec_index(v);
    recs[static_cast<std::size_t>(vr)].goal_cost =
        std::min(recs[static_cast<std::size_t>(vr)].goal_cost, c);
  }
  const std::int32_t start_rec = rec_index(sa);
  recs[static_cast<std::size_t>(start_rec)].g = Distance(sp, sc);
  open.emplace(recs[static_cast<std::size_t>(start_rec)].g + h(sa, sc.x, sc.y), start_rec);
  while (!open.empty()) {
    const auto [f, r] = open.top();
    open.pop();
    if (recs[static_cast<std::size_t>(r)].closed) continue;
    recs[static_cast<std::size_t>(r)].closed = true;
    if (r == goal_rec) break;
    ++result.stats.expanded_nodes;
    const Rec cur = recs[static_cast<std::size_t>(r)];
    const std::int32_t u = cur.lattice;
    const double gu = cur.g;
    if (u == ga) relax(r, goal_rec, gu + goal_tail, 0.0);
    if (std::isfinite(cur.goal_cost)) relax(r, goal_rec, gu + cur.goal_cost, 0.0);
    if (r == start_rec) {
      if (sa != ga && start->Allows(gc - sc) && goal->Allows(sc - gc) &&
          internal::SegmentVisible(view, sc, gc)) {
        relax(r, goal_rec, gu + m.Cost(sc, gc) + goal_tail, 0.0);
      }
      for (const auto& [v, c] : start_links) reach(r, rec_index(v), gu + c);
      continue;
    }
    // Taut-path pruning: a shortest path only bends at a corner around its blocked cell: it
    // leaves between its arrival direction d1 and the axis of d1's tangent quadrant towards
    // the cell (see Links), so only that sector of links is swept and followed.
    const Rec& parent = recs[static_cast<std::size_t>(cur.parent)];
    const std::int64_t d1x = cur.x - parent.x, d1y = cur.y - parent.y;
    const std::uint8_t code = m.codes[static_cast<std::size_t>(u)];
    const int bx = internal::CornerBx(code), by = internal::CornerBy(code);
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
      const Links& links = m.LinksOf(u);
      for (std::size_t i = 0; i < links.to.size(); ++i) {
        const double turn =
            Cross(d1, Point2{static_cast<double>(links.dx[i]), static_cast<double>(links.dy[i])});
        if (turn != 0.0 && (turn > 0) != (side > 0)) continue;
        reach(r, rec_index(links.to[i]), gu + links.cost[i]);
      }
      continue;
    }
    const Links& links = q == 0 ? m.EnsureSector(u, 0, ay, ax) : m.EnsureSector(u, 1, ax, ay);
    for (std::size_t i = 0; i < links.to.size(); ++i) {
      const std::int64_t ex = links.dx[i], ey = links.dy[i];
      if (q == 0) {
        if (ex * bx < 0 || ey * by > 0 || std::llabs(ey) * ax > ay * std::llabs(ex)) continue;
      } else {
        if (ex * bx > 0 || ey * by < 0 || std::llabs(ex) * ay > ax * std::llabs(ey)) continue;
      }
      reach(r, rec_index(links.to[i]), gu + links.cost[i]);
    }
  }
  if (direct && (!recs[static_cast<std::size_t>(goal_rec)].closed ||
                 m.Cost(sp, gp) <= recs[static_cast<std::size_t>(goal_rec)].g)) {
    return finish({sp, gp});
  }
  if (!recs[static_cast<std::size_t>(goal_rec)].closed) {
    return MakeError(ErrorCode::kNoPath,
                     "planning: no path from ({:.3f}, {:.3f}) to ({:.3f}, {:.3f}) in the "
                     "visibility graph",
                     result.start_used.x, result.start_used.y, result.goal_used.x,
                     result.goal_used.y);
  }
  std::vector<Point2> pts{gp};
  if (!(gc == gp)) pts.push_back(gc);
  // The goal record's parent chain, skipping the goal corner when it is also a graph node.
  for (std::int32_t r = recs[static_cast<std::size_t>(goal_rec)].parent; r >= 0;
       r = recs[static_cast<std::size_t>(r)].parent) {
    pts.push_back(m.LatticePoint(recs[static_cast<std::size_t>(r)].lattice));
  }
  pts.push_back(sp);
  std::reverse(pts.begin(), pts.end());
  return finish(std::move(pts));
}

}  // namespace floornav::planning
