#include "floornav/planning/internal/corner_graph.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace floornav::planning::internal {

void CornerGraph::Build(const mapping::OccupancyGrid& grid, const PlannerOptions& options) {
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
  ComputeCSpace(raw, params, cv::Rect(0, 0, W, H), cs.blocked);
  codes.assign(Stride() * (static_cast<std::size_t>(H) + 1), 0);
  node_count = 0;
  index.Build(View());
  SetCodes(0, H);
  ClearLinks();
  labels_dirty = true;
}

bool CornerGraph::Update(const mapping::OccupancyGrid& grid) {
  const auto& g1 = grid.geometry();
  // Bounding box of the changed raw cells.
  int x0 = g1.width, y0 = g1.height, x1 = -1, y1 = -1;
  const auto& a = raw.cells();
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
  if (x1 < 0) return false;
  raw = grid;
  const int k = params.subcells;
  const int infl = CSpaceInfluence(params);
  cv::Rect rect(x0 * k - infl, y0 * k - infl, (x1 - x0 + 1) * k + 2 * infl,
                (y1 - y0 + 1) * k + 2 * infl);
  rect &= cv::Rect(0, 0, W, H);
  ComputeCSpace(raw, params, rect, cs.blocked);
  RefreshRows(rect.y, rect.y + rect.height - 1);
  // Drop the cached links that looked at the changed area, and those of vanished corners.
  const int rx0 = rect.x - 2, ry0 = rect.y - 2, rx1 = rect.x + rect.width + 1,
            ry1 = rect.y + rect.height + 1;
  std::vector<std::int32_t> drop;
  for (const Links& links : slots) {
    const std::int32_t corner = links.corner;
    if (corner < 0) continue;
    const ScanBox& box = links.box;
    const bool touches = !(box.x1 < rx0 || box.x0 > rx1 || box.y1 < ry0 || box.y0 > ry1);
    if (touches || codes[static_cast<std::size_t>(corner)] == 0) drop.push_back(corner);
  }
  for (std::int32_t corner : drop) DropSlot(corner);
  labels_dirty = true;
  return true;
}

Point2 CornerGraph::ToLattice(Point2 p_map) const {
  Point2 p = (p_map - cs.geometry.origin) / cell_m;
  if (std::abs(p.x - std::round(p.x)) < 1e-7) p.x = std::round(p.x);
  if (std::abs(p.y - std::round(p.y)) < 1e-7) p.y = std::round(p.y);
  return p;
}

double CornerGraph::Cost(Point2 a, Point2 b) const {
  const double length = Distance(a, b);
  if (unknown_extra <= 0.0 || length <= 0.0) return length;
  const int k = params.subcells;
  const int n = std::max(1, static_cast<int>(std::ceil(2.0 * length / k)));
  int unknown = 0;
  for (int i = 0; i < n; ++i) {
    const Point2 p = a + ((i + 0.5) / n) * (b - a);
    const int x = static_cast<int>(std::floor(p.x / k)), y = static_cast<int>(std::floor(p.y / k));
    if (x >= 0 && y >= 0 && x < raw.width() && y < raw.height() &&
        raw.at(x, y) == mapping::CellState::kUnknown)
      ++unknown;
  }
  return length * (1.0 + unknown_extra * unknown / n);
}

// After the C-space cells of rows [cy0, cy1] changed: the index and the corner codes there.
void CornerGraph::RefreshRows(int cy0, int cy1) {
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

void CornerGraph::SetCodes(int ly0, int ly1) {
  for (int ly = ly0; ly <= ly1; ++ly) {
    for (const auto& p : index.Points(ly)) {
      codes[static_cast<std::size_t>(ly) * Stride() + static_cast<std::size_t>(p.x)] = p.code;
      node_count += p.code != 0;
    }
  }
}

void CornerGraph::DropSlot(std::int32_t lattice) const {
  std::int32_t* found = slot_of.Find(lattice);
  if (found == nullptr || *found < 0) return;
  const std::int32_t s = *found;
  link_count -= static_cast<std::int64_t>(slots[static_cast<std::size_t>(s)].to.size());
  slots[static_cast<std::size_t>(s)] = Links{};
  free_slots.push_back(s);
  *found = -1;
}

void CornerGraph::ClearLinks() const {
  slot_of.Clear();
  slots.clear();
  free_slots.clear();
  link_count = 0;
}

Links& CornerGraph::SlotFor(std::int32_t u) const {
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

const Links& CornerGraph::EnsureSector(std::int32_t u, int q, std::int64_t num,
                                       std::int64_t den) const {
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
  const int bx = CornerBx(code), by = CornerBy(code);
  // Sweep m in (covered, num/den] (or [0, num/den] the first time). In Q0 the local slope
  // |dx|/|dy| is 1/m, in Q1 it is m.
  const bool started = links.started[qi];
  const std::int64_t lo_n = started ? links.cov_num[qi] : 0;
  const std::int64_t lo_d = started ? links.cov_den[qi] : 1;
  SlopeBound lo, hi;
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
  ScanSector(
      View(), index, codes, ux, uy, qx, qy, lo, hi,
      [&](int x, int y) {
        const std::int32_t v = LatticeId(x, y);
        if (v == u) return;
        const long dx = x - ux, dy = y - uy;
        if (!Tangent(codes[static_cast<std::size_t>(v)], dx, dy)) return;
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

void CornerGraph::ComputeLabels() const {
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
  auto gap = [&](const std::vector<Run>& r, std::size_t g) {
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

std::int32_t CornerGraph::LabelAt(int cx, int cy) const {
  const auto& r = index.Runs(cy);
  const auto g =
      std::partition_point(r.begin(), r.end(), [&](const Run& run) { return run.e <= cx; }) -
      r.begin();
  return gap_label[static_cast<std::size_t>(gap_off[static_cast<std::size_t>(cy)] + g)];
}

std::vector<std::int32_t> CornerGraph::FreeCellsAt(Point2 p) const {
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

std::optional<Anchor> CornerGraph::MakeAnchor(Point2 p) const {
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

std::optional<Point2> CornerGraph::NearestFreePoint(
    Point2 p, double max_cells, const std::vector<std::int32_t>* allowed) const {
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

std::vector<std::int32_t> CornerGraph::LabelsOf(const Anchor& a) const {
  std::vector<std::int32_t> out;
  for (std::int32_t c : a.cells) out.push_back(LabelAt(c % W, c / W));
  return out;
}

}  // namespace floornav::planning::internal
