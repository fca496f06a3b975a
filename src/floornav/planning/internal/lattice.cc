#include "floornav/planning/internal/lattice.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace floornav::planning::internal {

std::uint8_t CornerCode(const CellView& view, int x, int y) {
  const bool ll = view.Blocked(x - 1, y - 1);
  const bool lr = view.Blocked(x, y - 1);
  const bool ul = view.Blocked(x - 1, y);
  const bool ur = view.Blocked(x, y);
  if (ll + lr + ul + ur != 1) return 0;
  if (ll) return 1;  // (-1, -1)
  if (lr) return 2;  // (+1, -1)
  if (ul) return 3;  // (-1, +1)
  return 4;          // (+1, +1)
}

namespace {

// A non-negative slope num / den (X per unit Y); den == 0 is +infinity.
struct Slope {
  std::int64_t num = 0;
  std::int64_t den = 1;
};
inline bool Less(Slope a, Slope b) { return a.num * b.den < b.num * a.den; }
inline bool Equal(Slope a, Slope b) { return a.num * b.den == b.num * a.den; }
inline bool IsInf(Slope s) { return s.den == 0; }

struct Interval {
  Slope lo, hi;
  bool lo_open = true, hi_open = true;
};

// floor(s * j) and ceil(s * j) for finite s.
inline std::int64_t FloorMul(Slope s, std::int64_t j) { return (s.num * j) / s.den; }
inline std::int64_t CeilMul(Slope s, std::int64_t j) { return (s.num * j + s.den - 1) / s.den; }

// Removes from `set` (sorted, disjoint) the open intervals `cuts` (sorted by lo) and the points.
void Subtract(std::vector<Interval>& set, const std::vector<Interval>& cuts,
              const std::vector<Slope>& points, std::vector<Interval>& scratch) {
  if (cuts.empty() && points.empty()) return;
  scratch.clear();
  // Turn points into degenerate closed cuts merged with the open cuts by order of lo.
  std::size_t ci = 0, pi = 0;
  for (const Interval& in : set) {
    Interval cur = in;
    bool alive = true;
    // Skip cuts entirely before cur.
    while (alive) {
      // Next removal: whichever of cuts[ci] / points[pi] starts first.
      const bool have_cut = ci < cuts.size();
      const bool have_pt = pi < points.size();
      if (!have_cut && !have_pt) break;
      bool use_pt;
      if (have_cut && have_pt) {
        use_pt = !Less(cuts[ci].lo, points[pi]);
      } else {
        use_pt = have_pt;
      }
      if (use_pt) {
        const Slope p = points[pi];
        // Entirely before the interval start?
        if (Less(p, cur.lo) || (Equal(p, cur.lo) && cur.lo_open)) {
          ++pi;
          continue;
        }
        // Beyond the end: stop processing this interval.
        if (Less(cur.hi, p) || (Equal(p, cur.hi) && cur.hi_open)) break;
        // p inside cur: split.
        if (Equal(p, cur.lo)) {
          cur.lo_open = true;
        } else if (Equal(p, cur.hi)) {
          cur.hi_open = true;
        } else {
          scratch.push_back({cur.lo, p, cur.lo_open, true});
          cur.lo = p;
          cur.lo_open = true;
        }
        ++pi;
      } else {
        const Interval& c = cuts[ci];  // open (c.lo, c.hi)
        // Cut entirely before cur: c.hi <= cur.lo.
        if (!Less(cur.lo, c.hi)) {
          ++ci;
          continue;
        }
        // Cut entirely after cur: c.lo >= cur.hi.
        if (!Less(c.lo, cur.hi)) break;
        // Overlap. Left part: [cur.lo, c.lo] if cur.lo < c.lo or (== and closed).
        if (Less(cur.lo, c.lo)) {
          scratch.push_back({cur.lo, c.lo, cur.lo_open, false});
        } else if (Equal(cur.lo, c.lo) && !cur.lo_open) {
          scratch.push_back({cur.lo, cur.lo, false, false});
        }
        // Right part: [c.hi, cur.hi].
        if (Less(c.hi, cur.hi) || (Equal(c.hi, cur.hi) && !cur.hi_open && !IsInf(c.hi))) {
          cur.lo = c.hi;
          cur.lo_open = false;
          ++ci;
        } else {
          alive = false;
          // The cut may reach into the next interval too: keep it.
        }
      }
    }
    if (alive) scratch.push_back(cur);
  }
  set.swap(scratch);
}

inline bool Contains(const Interval& in, Slope s) {
  const bool after_lo = Less(in.lo, s) || (!in.lo_open && Equal(in.lo, s));
  const bool before_hi = Less(s, in.hi) || (!in.hi_open && Equal(in.hi, s));
  return after_lo && before_hi;
}

struct Quadrant {
  const CellView& view;
  int ox, oy, qx, qy;
  bool Blocked(std::int64_t i, std::int64_t j) const {
    const int cx = qx > 0 ? ox + static_cast<int>(i) : ox - 1 - static_cast<int>(i);
    const int cy = qy > 0 ? oy + static_cast<int>(j) : oy - 1 - static_cast<int>(j);
    return view.Blocked(cx, cy);
  }
  int GlobalX(std::int64_t a) const { return ox + qx * static_cast<int>(a); }
  int GlobalY(std::int64_t b) const { return oy + qy * static_cast<int>(b); }
  int CellX(std::int64_t i) const {
    return qx > 0 ? ox + static_cast<int>(i) : ox - 1 - static_cast<int>(i);
  }
  int CellY(std::int64_t j) const {
    return qy > 0 ? oy + static_cast<int>(j) : oy - 1 - static_cast<int>(j);
  }
};

void ScanQuadrant(const CellView& view, const LatticeIndex& index,
                  const std::vector<std::uint8_t>& codes, int ox, int oy, int qx, int qy,
                  const Interval& initial, const std::function<void(int, int)>& on_node,
                  ScanBox* bbox) {
  const Quadrant q{view, ox, oy, qx, qy};
  const std::int64_t local_w = qx > 0 ? view.width() - ox : ox;   // cells before the edge
  const std::int64_t local_h = qy > 0 ? view.height() - oy : oy;  // bands before the edge
  if (local_w <= 0 || local_h <= 0) return;
  const std::size_t stride = static_cast<std::size_t>(view.width()) + 1;
  // Scratch buffers kept per thread (a sweep runs per expanded corner: no allocations).
  thread_local std::vector<Interval> set, cuts, scratch;
  thread_local std::vector<Slope> points;
  thread_local std::vector<std::pair<std::int64_t, std::int64_t>> local_runs;
  set.clear();
  set.push_back(initial);
  for (std::int64_t j = 0;; ++j) {
    if (set.empty()) break;
    points.clear();
    if (j >= 1) {
      // Corners on lattice row j, and the pinch points there: only the indexed points (every
      // other lattice point has no corner and no pinch).
      const int gy = q.GlobalY(j);
      const auto& pts = index.Points(gy);
      for (const Interval& in : set) {
        std::int64_t a0 = CeilMul(in.lo, j);
        std::int64_t a1 = IsInf(in.hi) ? local_w : FloorMul(in.hi, j);
        a0 = std::max<std::int64_t>(a0, 1);
        a1 = std::min<std::int64_t>(a1, local_w);
        if (a0 > a1) continue;
        const std::int64_t gx0 = qx > 0 ? ox + a0 : ox - a1;
        const std::int64_t gx1 = qx > 0 ? ox + a1 : ox - a0;
        auto it = std::partition_point(pts.begin(), pts.end(),
                                       [&](const LatticePt& p) { return p.x < gx0; });
        for (; it != pts.end() && it->x <= gx1; ++it) {
          const std::int64_t a = qx > 0 ? it->x - ox : ox - it->x;
          const Slope s{a, j};
          if (!Contains(in, s)) continue;
          if (codes[static_cast<std::size_t>(gy) * stride + static_cast<std::size_t>(it->x)] != 0) {
            on_node(it->x, gy);
          }
          if (q.Blocked(a, j - 1) && q.Blocked(a - 1, j)) points.push_back(s);
        }
      }
    }
    if (j >= local_h) break;
    // Band j: blocked runs of cells cut open slope intervals.
    cuts.clear();
    const auto& runs = index.Runs(q.CellY(j));
    for (const Interval& in : set) {
      std::int64_t i0 = j == 0 ? 0 : FloorMul(in.lo, j) - 1;
      std::int64_t i1 = IsInf(in.hi) ? local_w : CeilMul(in.hi, j + 1);
      i0 = std::max<std::int64_t>(i0, 0);
      i1 = std::min<std::int64_t>(i1, local_w);
      if (bbox) {
        bbox->Add(q.CellX(i0), q.CellY(j));
        bbox->Add(q.CellX(i1), q.CellY(j));
      }
      // The blocked cells of [i0, i1] in local order: the row's runs, then the outside cell.
      local_runs.clear();
      auto add = [&](std::int64_t l0, std::int64_t l1) {
        if (!local_runs.empty() && local_runs.back().second + 1 >= l0) {
          local_runs.back().second = std::max(local_runs.back().second, l1);
        } else {
          local_runs.emplace_back(l0, l1);
        }
      };
      const std::int64_t in_end = std::min<std::int64_t>(i1, local_w - 1);
      if (i0 <= in_end) {
        if (qx > 0) {
          const std::int64_t g0 = ox + i0, g1 = ox + in_end;
          auto it = std::partition_point(runs.begin(), runs.end(),
                                         [&](const Run& r) { return r.e <= g0; });
          for (; it != runs.end() && it->s <= g1; ++it) {
            add(std::max<std::int64_t>(it->s - ox, i0),
                std::min<std::int64_t>(it->e - 1 - ox, in_end));
          }
        } else {
          const std::int64_t g0 = ox - 1 - in_end, g1 = ox - 1 - i0;
          auto it = std::partition_point(runs.begin(), runs.end(),
                                         [&](const Run& r) { return r.s <= g1; });
          while (it != runs.begin()) {
            --it;
            if (it->e - 1 < g0) break;
            add(std::max<std::int64_t>(ox - it->e, i0),
                std::min<std::int64_t>(ox - 1 - it->s, in_end));
          }
        }
      }
      if (i1 >= local_w) add(local_w, local_w);
      for (const auto& [l0, l1] : local_runs) {
        const Slope lo{l0, j + 1};
        const Slope hi = j == 0 ? Slope{1, 0} : Slope{l1 + 1, j};
        cuts.push_back({lo, hi, true, true});
      }
    }
    const auto by_lo = [](const Interval& a, const Interval& b) { return Less(a.lo, b.lo); };
    if (!std::is_sorted(cuts.begin(), cuts.end(), by_lo))
      std::sort(cuts.begin(), cuts.end(), by_lo);
    // Merge overlapping cuts (open intervals that overlap or whose union is contiguous).
    if (cuts.size() > 1) {
      std::size_t w = 0;
      for (std::size_t r = 1; r < cuts.size(); ++r) {
        if (Less(cuts[r].lo, cuts[w].hi)) {
          if (Less(cuts[w].hi, cuts[r].hi)) cuts[w].hi = cuts[r].hi;
        } else {
          cuts[++w] = cuts[r];
        }
      }
      cuts.resize(w + 1);
    }
    const auto by_slope = [](Slope a, Slope b) { return Less(a, b); };
    if (!std::is_sorted(points.begin(), points.end(), by_slope)) {
      std::sort(points.begin(), points.end(), by_slope);
    }
    Subtract(set, cuts, points, scratch);
  }
}

void ScanAxis(const CellView& view, const std::vector<std::uint8_t>& codes, int ox, int oy, int dx,
              int dy, const std::function<void(int, int)>& on_node, ScanBox* bbox) {
  const std::size_t stride = static_cast<std::size_t>(view.width()) + 1;
  int x = ox, y = oy;
  for (;;) {
    // Cells on both sides of the unit step from (x, y) to (x + dx, y + dy).
    int c1x, c1y, c2x, c2y;
    if (dx != 0) {
      const int cx = dx > 0 ? x : x - 1;
      c1x = c2x = cx;
      c1y = y;
      c2y = y - 1;
    } else {
      const int cy = dy > 0 ? y : y - 1;
      c1y = c2y = cy;
      c1x = x;
      c2x = x - 1;
    }
    if (bbox) {
      bbox->Add(c1x, c1y);
      bbox->Add(c2x, c2y);
    }
    if (view.Blocked(c1x, c1y) && view.Blocked(c2x, c2y)) return;
    x += dx;
    y += dy;
    if (codes[static_cast<std::size_t>(y) * stride + static_cast<std::size_t>(x)] != 0) {
      on_node(x, y);
    }
    const bool ll = view.Blocked(x - 1, y - 1), lr = view.Blocked(x, y - 1);
    const bool ul = view.Blocked(x - 1, y), ur = view.Blocked(x, y);
    if ((ll && ur) || (lr && ul)) return;
  }
}

}  // namespace

void LatticeIndex::RowRuns(const CellView& view, int cy) {
  auto& out = runs_[static_cast<std::size_t>(cy)];
  out.clear();
  const std::uint8_t* row = view.Row(cy);
  const int w = view.width();
  int x = 0;
  while (x < w) {
    // Skip free cells eight at a time.
    while (x + 8 <= w) {
      std::uint64_t word;
      std::memcpy(&word, row + x, 8);
      if (word != 0) break;
      x += 8;
    }
    while (x < w && row[x] == 0) ++x;
    if (x >= w) break;
    const int s = x;
    while (x < w && row[x] != 0) ++x;
    out.push_back({s, x});
  }
}

void LatticeIndex::RowPoints(const CellView& view, int ly) {
  auto& out = points_[static_cast<std::size_t>(ly)];
  out.clear();
  // Candidates: where row ly - 1 or row ly changes between blocked and free (the run ends), and
  // the two edges; merged in increasing x. Rows outside the grid are blocked throughout.
  static const std::vector<Run> kNone;
  const auto& a = ly >= 1 ? runs_[static_cast<std::size_t>(ly) - 1] : kNone;
  const auto& b = ly < height_ ? runs_[static_cast<std::size_t>(ly)] : kNone;
  const std::uint8_t* lower = ly >= 1 ? view.Row(ly - 1) : nullptr;
  const std::uint8_t* upper = ly < height_ ? view.Row(ly) : nullptr;
  auto cell = [&](const std::uint8_t* row, int x) {
    return row == nullptr || x < 0 || x >= width_ || row[x] != 0;
  };
  std::size_t i = 0, j = 0;  // boundary 2 * run + (0 start, 1 end)
  int last = -1;
  auto boundary = [](const std::vector<Run>& r, std::size_t k) {
    return k / 2 < r.size() ? (k % 2 ? r[k / 2].e : r[k / 2].s) : (1 << 30);
  };
  auto visit = [&](int x) {
    if (x <= last) return;
    last = x;
    const bool ll = cell(lower, x - 1), lr = cell(lower, x);
    const bool ul = cell(upper, x - 1), ur = cell(upper, x);
    const int n = ll + lr + ul + ur;
    std::uint8_t code = 0;
    if (n == 1) code = ll ? 1 : lr ? 2 : ul ? 3 : 4;
    const bool pinch = n == 2 && ((ll && ur) || (lr && ul));
    if (code != 0 || pinch) out.push_back({x, code});
  };
  visit(0);
  for (;;) {
    const int xa = boundary(a, i), xb = boundary(b, j);
    const int x = std::min(xa, xb);
    if (x > width_) break;
    visit(x);
    if (xa == x) ++i;
    if (xb == x) ++j;
  }
  visit(width_);
}

void LatticeIndex::Build(const CellView& view) {
  width_ = view.width();
  height_ = view.height();
  runs_.assign(static_cast<std::size_t>(height_), {});
  points_.assign(static_cast<std::size_t>(height_) + 1, {});
  for (int cy = 0; cy < height_; ++cy) RowRuns(view, cy);
  for (int ly = 0; ly <= height_; ++ly) RowPoints(view, ly);
}

void LatticeIndex::UpdateRows(const CellView& view, int y0, int y1) {
  y0 = std::max(y0, 0);
  y1 = std::min(y1, height_ - 1);
  for (int cy = y0; cy <= y1; ++cy) RowRuns(view, cy);
  for (int ly = y0; ly <= y1 + 1; ++ly) RowPoints(view, ly);
}

void ScanVisible(const CellView& view, const LatticeIndex& index,
                 const std::vector<std::uint8_t>& codes, int ox, int oy, unsigned quadrant_mask,
                 const std::function<void(int, int)>& on_node, ScanBox* bbox) {
  for (unsigned qi = 0; qi < 4; ++qi) {
    if (quadrant_mask & (1u << qi)) {
      ScanQuadrant(view, index, codes, ox, oy, (qi & 1) ? -1 : 1, (qi & 2) ? -1 : 1,
                   Interval{Slope{0, 1}, Slope{1, 0}, true, true}, on_node, bbox);
    }
  }
  static constexpr int kAxis[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  for (unsigned a = 0; a < 4; ++a) {
    if (quadrant_mask & (1u << (4 + a))) {
      ScanAxis(view, codes, ox, oy, kAxis[a][0], kAxis[a][1], on_node, bbox);
    }
  }
}

void ScanSector(const CellView& view, const LatticeIndex& index,
                const std::vector<std::uint8_t>& codes, int ox, int oy, int qx, int qy,
                SlopeBound lo, SlopeBound hi, const std::function<void(int, int)>& on_node,
                ScanBox* bbox) {
  // Normalise infinities to 1/0 so that the rational comparisons work.
  if (lo.den == 0) lo.num = 1;
  if (hi.den == 0) hi.num = 1;
  const Slope l{lo.num, lo.den}, h{hi.num, hi.den};
  if (Less(h, l) || (Equal(l, h) && (lo.open || hi.open))) return;
  const bool y_axis = l.num == 0 && !lo.open;
  const bool x_axis = IsInf(h) && !hi.open;
  // The open quadrant part: (0, inf) intersected with the sector.
  Interval in{l, h, lo.open || l.num == 0, hi.open || IsInf(h)};
  const bool empty = Equal(l, h) ? (l.num == 0 || IsInf(l)) : false;
  if (!empty) ScanQuadrant(view, index, codes, ox, oy, qx, qy, in, on_node, bbox);
  if (y_axis) ScanAxis(view, codes, ox, oy, 0, qy, on_node, bbox);
  if (x_axis) ScanAxis(view, codes, ox, oy, qx, 0, on_node, bbox);
}

void ScanVisible(const CellView& view, const std::vector<std::uint8_t>& codes, int ox, int oy,
                 unsigned quadrant_mask, const std::function<void(int, int)>& on_node,
                 ScanBox* bbox) {
  LatticeIndex index;
  index.Build(view);
  ScanVisible(view, index, codes, ox, oy, quadrant_mask, on_node, bbox);
}

bool SegmentVisible(const CellView& view, Point2 a, Point2 b) {
  const Point2 d = b - a;
  if (d.x == 0.0 && d.y == 0.0) {
    const int cx = static_cast<int>(std::floor(a.x)), cy = static_cast<int>(std::floor(a.y));
    return !(view.Blocked(cx, cy) && view.Blocked(cx - 1, cy) && view.Blocked(cx, cy - 1) &&
             view.Blocked(cx - 1, cy - 1));
  }
  if (d.y == 0.0 || d.x == 0.0) {
    // Axis-parallel: along a grid line (check both sides and pinches) or inside one strip.
    const bool horizontal = d.y == 0.0;
    const double fixed = horizontal ? a.y : a.x;
    double lo = horizontal ? std::min(a.x, b.x) : std::min(a.y, b.y);
    double hi = horizontal ? std::max(a.x, b.x) : std::max(a.y, b.y);
    auto blocked = [&](int along, int across) {
      return horizontal ? view.Blocked(along, across) : view.Blocked(across, along);
    };
    const int first = static_cast<int>(std::floor(lo));
    const int last = static_cast<int>(std::ceil(hi)) - 1;
    if (fixed == std::floor(fixed)) {
      const int line = static_cast<int>(fixed);
      for (int c = first; c <= last; ++c) {
        if (blocked(c, line) && blocked(c, line - 1)) return false;
        // Interior lattice point at c + 1 (strictly between lo and hi).
        const double p = c + 1;
        if (p > lo && p < hi) {
          const bool ll = blocked(c, line - 1), ul = blocked(c, line);
          const bool lr = blocked(c + 1, line - 1), ur = blocked(c + 1, line);
          if ((ll && ur) || (lr && ul)) return false;
        }
      }
      return true;
    }
    const int strip = static_cast<int>(std::floor(fixed));
    for (int c = first; c <= last; ++c) {
      if (blocked(c, strip)) return false;
    }
    return true;
  }
  const int sx = d.x > 0 ? 1 : -1, sy = d.y > 0 ? 1 : -1;
  int cx = static_cast<int>(std::floor(a.x));
  int cy = static_cast<int>(std::floor(a.y));
  if (sx < 0 && a.x == std::floor(a.x)) --cx;
  if (sy < 0 && a.y == std::floor(a.y)) --cy;
  double nx = sx > 0 ? cx + 1 : cx;
  double ny = sy > 0 ? cy + 1 : cy;
  const double adx = std::abs(d.x), ady = std::abs(d.y);
  for (;;) {
    if (view.Blocked(cx, cy)) return false;
    const double rx = std::abs(nx - a.x), ry = std::abs(ny - a.y);
    const double tx = rx * ady, ty = ry * adx;  // t * |dx| * |dy|
    if (tx < ty) {
      if (rx >= adx) return true;
      cx += sx;
      nx += sx;
    } else if (ty < tx) {
      if (ry >= ady) return true;
      cy += sy;
      ny += sy;
    } else {
      if (rx >= adx) return true;
      if (view.Blocked(cx + sx, cy) && view.Blocked(cx, cy + sy)) return false;
      cx += sx;
      cy += sy;
      nx += sx;
      ny += sy;
    }
  }
}

}  // namespace floornav::planning::internal
