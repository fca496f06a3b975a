#include "floornav/sim/internal/scene.h"

#include <algorithm>
#include <cmath>

#include "floornav/core/check.h"

namespace floornav::sim::internal {
namespace {

// sRGB-ish 8-bit to linear-ish 0..1 (gamma 2.2 approximation).
float ToLinear(int c) { return std::pow(static_cast<float>(c) / 255.0f, 2.2f); }

std::vector<Point2> RectPoly(const Pose2& pose, double sx, double sy) {
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  std::vector<Point2> out;
  const double hx = sx / 2, hy = sy / 2;
  for (auto [x, y] : {std::pair{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}}) {
    out.push_back({pose.x + c * x - s * y, pose.y + s * x + c * y});
  }
  return out;
}

void ProjectOnto(const std::vector<Point2>& poly, Point2 axis, double* lo, double* hi) {
  *lo = *hi = Dot(poly[0], axis);
  for (const auto& p : poly) {
    const double d = Dot(p, axis);
    *lo = std::min(*lo, d);
    *hi = std::max(*hi, d);
  }
}

bool SeparatedByEdgesOf(const std::vector<Point2>& a, const std::vector<Point2>& b) {
  const std::size_t n = a.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Point2 e = a[(i + 1) % n] - a[i];
    const Point2 axis{e.y, -e.x};
    double alo, ahi, blo, bhi;
    ProjectOnto(a, axis, &alo, &ahi);
    ProjectOnto(b, axis, &blo, &bhi);
    const double eps = 1e-12 * (1 + std::abs(alo) + std::abs(ahi));
    if (ahi <= blo + eps || bhi <= alo + eps) return true;
  }
  return false;
}

}  // namespace

int TextureKindFromName(const std::string& name) {
  if (name == "plain") return kPlain;
  if (name == "speckle") return kSpeckle;
  if (name == "carpet") return kCarpet;
  if (name == "tiles") return kTiles;
  if (name == "planks") return kPlanks;
  return -1;
}

Shade MakeShade(const Material& m) {
  Shade s;
  FLOORNAV_CHECK(m.color_rgb.size() == 3 && m.grout_rgb.size() == 3);
  s.bgr = {ToLinear(m.color_rgb[2]), ToLinear(m.color_rgb[1]), ToLinear(m.color_rgb[0])};
  s.grout_bgr = {ToLinear(m.grout_rgb[2]), ToLinear(m.grout_rgb[1]), ToLinear(m.grout_rgb[0])};
  s.texture = std::max(0, TextureKindFromName(m.texture));
  s.scale_m = static_cast<float>(m.texture_scale_m);
  s.contrast = static_cast<float>(m.texture_contrast);
  s.grout_width_m = static_cast<float>(m.grout_width_m);
  s.gloss = static_cast<float>(m.gloss);
  return s;
}

Prism MakePrism(std::vector<Point2> poly, double zmin, double zmax, int shade) {
  Prism p;
  // Counter-clockwise.
  double area = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) area += Cross(poly[i], poly[(i + 1) % poly.size()]);
  if (area < 0) std::reverse(poly.begin(), poly.end());
  p.poly = std::move(poly);
  p.zmin = zmin;
  p.zmax = zmax;
  p.shade = shade;
  p.lo = p.hi = p.poly[0];
  const std::size_t n = p.poly.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Point2 a = p.poly[i], b = p.poly[(i + 1) % n];
    const Point2 e = b - a;
    const Point2 nrm = Point2{e.y, -e.x} / Norm(e);
    p.normals.push_back(nrm);
    p.offsets.push_back(Dot(nrm, a));
    p.lo = {std::min(p.lo.x, a.x), std::min(p.lo.y, a.y)};
    p.hi = {std::max(p.hi.x, a.x), std::max(p.hi.y, a.y)};
  }
  return p;
}

namespace {

// Runs of cells in `state` along each row of the grid, each one box of the given shade.
void AddCellRuns(const mapping::OccupancyGrid& grid, mapping::CellState state, double height_m,
                 int shade, Scene& s) {
  const auto& geo = grid.geometry();
  for (int y = 0; y < geo.height; ++y) {
    int x = 0;
    while (x < geo.width) {
      if (grid.at(x, y) != state) {
        ++x;
        continue;
      }
      int x1 = x;
      while (x1 < geo.width && grid.at(x1, y) == state) ++x1;
      const Point2 lo = geo.origin + Point2{x * geo.resolution_m, y * geo.resolution_m};
      const Point2 hi = geo.origin + Point2{x1 * geo.resolution_m, (y + 1) * geo.resolution_m};
      s.prisms.push_back(MakePrism({lo, {hi.x, lo.y}, hi, {lo.x, hi.y}}, 0.0, height_m, shade));
      x = x1;
    }
  }
}

// A ROS map's occupied cells as walls; with solid_unknown also its unknown cells and a ring one
// cell wide around the image as void, so nothing outside the map's free cells is floor.
template <class ShadeOf>
void AddGridWalls(const GridWalls& gw, ShadeOf&& shade, Scene& s) {
  AddCellRuns(gw.grid, mapping::CellState::kOccupied, gw.height_m, shade(gw.material), s);
  if (!gw.solid_unknown) return;
  const int void_shade = shade(gw.void_material);
  AddCellRuns(gw.grid, mapping::CellState::kUnknown, gw.height_m, void_shade, s);
  const auto& geo = gw.grid.geometry();
  const double r = geo.resolution_m;
  const Point2 lo = geo.origin, hi = geo.origin + Point2{geo.width_m(), geo.height_m()};
  const auto ring = [&](Point2 a, Point2 b) {
    s.prisms.push_back(MakePrism({a, {b.x, a.y}, b, {a.x, b.y}}, 0.0, gw.height_m, void_shade));
  };
  ring({lo.x - r, lo.y - r}, {hi.x + r, lo.y});  // south, with the corners
  ring({lo.x - r, hi.y}, {hi.x + r, hi.y + r});  // north, with the corners
  ring({lo.x - r, lo.y}, {lo.x, hi.y});          // west
  ring({hi.x, lo.y}, {hi.x + r, hi.y});          // east
}

}  // namespace

Scene BuildScene(const World& world) {
  Scene s;
  s.bounds_min = world.bounds_min;
  s.bounds_max = world.bounds_max;
  auto shade = [&](const Material& m) {
    s.shades.push_back(MakeShade(m));
    return static_cast<int>(s.shades.size() - 1);
  };
  s.shades.push_back(MakeShade(world.floor));  // shade 0: the floor
  for (const auto& w : world.walls) {
    const int sh = shade(w.material);
    for (std::size_t i = 1; i < w.points.size(); ++i) {
      const Point2 a = w.points[i - 1], b = w.points[i];
      const Point2 d = (b - a) / Norm(b - a);
      const Point2 n{-d.y, d.x};
      const double h = w.thickness_m / 2;
      // Extend by half the thickness so consecutive segments close their corners.
      const Point2 a2 = a - h * d, b2 = b + h * d;
      s.prisms.push_back(
          MakePrism({a2 - h * n, b2 - h * n, b2 + h * n, a2 + h * n}, 0.0, w.height_m, sh));
    }
  }
  for (const auto& b : world.boxes) {
    s.prisms.push_back(
        MakePrism(RectPoly(b.pose, b.size_x_m, b.size_y_m), 0.0, b.height_m, shade(b.material)));
  }
  for (const auto& c : world.cylinders) {
    s.circles.push_back({c.center, c.radius_m, 0.0, c.height_m, shade(c.material)});
  }
  for (const auto& t : world.tables) {
    const int sh = shade(t.material);
    s.prisms.push_back(MakePrism(RectPoly(t.pose, t.size_x_m, t.size_y_m),
                                 t.height_m - t.top_thickness_m, t.height_m, sh));
    const double hx = t.size_x_m / 2 - t.leg_inset_m, hy = t.size_y_m / 2 - t.leg_inset_m;
    for (auto [x, y] : {std::pair{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}}) {
      const Point2 c = t.pose * Point2{x, y};
      s.circles.push_back({c, t.leg_radius_m, 0.0, t.height_m - t.top_thickness_m, sh});
    }
  }
  if (world.grid_walls) AddGridWalls(*world.grid_walls, shade, s);
  return s;
}

GridIndex::GridIndex(const Scene& scene, double cell_m) : cell_m_(cell_m) {
  FLOORNAV_CHECK(cell_m > 0);
  Point2 lo = scene.bounds_min, hi = scene.bounds_max;
  for (const auto& p : scene.prisms) {
    lo = {std::min(lo.x, p.lo.x), std::min(lo.y, p.lo.y)};
    hi = {std::max(hi.x, p.hi.x), std::max(hi.y, p.hi.y)};
  }
  for (const auto& c : scene.circles) {
    lo = {std::min(lo.x, c.c.x - c.r), std::min(lo.y, c.c.y - c.r)};
    hi = {std::max(hi.x, c.c.x + c.r), std::max(hi.y, c.c.y + c.r)};
  }
  origin_ = lo - Point2{cell_m, cell_m};
  nx_ = static_cast<int>(std::ceil((hi.x - origin_.x) / cell_m)) + 1;
  ny_ = static_cast<int>(std::ceil((hi.y - origin_.y) / cell_m)) + 1;
  std::vector<std::vector<std::int32_t>> lists(static_cast<std::size_t>(nx_) * ny_);
  auto cell_poly = [&](int x, int y) {
    const Point2 o = origin_ + Point2{x * cell_m, y * cell_m};
    return std::vector<Point2>{o, o + Point2{cell_m, 0}, o + Point2{cell_m, cell_m},
                               o + Point2{0, cell_m}};
  };
  auto for_box = [&](Point2 a, Point2 b, auto&& f) {
    const int x0 = std::max(0, static_cast<int>(std::floor((a.x - origin_.x) / cell_m)));
    const int y0 = std::max(0, static_cast<int>(std::floor((a.y - origin_.y) / cell_m)));
    const int x1 = std::min(nx_ - 1, static_cast<int>(std::floor((b.x - origin_.x) / cell_m)));
    const int y1 = std::min(ny_ - 1, static_cast<int>(std::floor((b.y - origin_.y) / cell_m)));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) f(x, y);
  };
  for (std::size_t i = 0; i < scene.prisms.size(); ++i) {
    const auto& p = scene.prisms[i];
    for_box(p.lo, p.hi, [&](int x, int y) {
      // Inclusive of touching: a ray along a cell border must still find the prism.
      std::vector<Point2> cp = cell_poly(x, y);
      const double e = 1e-9;
      cp[0] -= Point2{e, e};
      cp[1] += Point2{e, -e};
      cp[2] += Point2{e, e};
      cp[3] += Point2{-e, e};
      if (ConvexOverlap(p.poly, cp)) lists[Cell(x, y)].push_back(static_cast<std::int32_t>(i));
    });
  }
  for (std::size_t i = 0; i < scene.circles.size(); ++i) {
    const auto& c = scene.circles[i];
    for_box(c.c - Point2{c.r, c.r}, c.c + Point2{c.r, c.r}, [&](int x, int y) {
      if (ConvexCircleOverlap(cell_poly(x, y), c.c, c.r + 1e-9))
        lists[Cell(x, y)].push_back(~static_cast<std::int32_t>(i));
    });
  }
  start_.assign(lists.size() + 1, 0);
  for (std::size_t i = 0; i < lists.size(); ++i)
    start_[i + 1] = start_[i] + static_cast<std::int32_t>(lists[i].size());
  ids_.reserve(start_.back());
  for (const auto& l : lists) ids_.insert(ids_.end(), l.begin(), l.end());
}

void GridIndex::CellsInPolygon(const std::vector<Point2>& poly, std::vector<int>* cells) const {
  cells->clear();
  if (poly.empty() || nx_ == 0) return;
  // Scan each row of cells: the polygon's x-extent within the row's y-strip.
  double ylo = poly[0].y, yhi = poly[0].y;
  for (auto p : poly) {
    ylo = std::min(ylo, p.y);
    yhi = std::max(yhi, p.y);
  }
  const int r0 = std::max(0, static_cast<int>(std::floor((ylo - origin_.y) / cell_m_)));
  const int r1 = std::min(ny_ - 1, static_cast<int>(std::floor((yhi - origin_.y) / cell_m_)));
  const std::size_t n = poly.size();
  for (int r = r0; r <= r1; ++r) {
    const double sy0 = origin_.y + r * cell_m_, sy1 = sy0 + cell_m_;
    double xlo = 1e300, xhi = -1e300;
    for (std::size_t i = 0; i < n; ++i) {
      Point2 a = poly[i], b = poly[(i + 1) % n];
      // Clip the edge to the strip.
      if (a.y > b.y) std::swap(a, b);
      if (b.y < sy0 || a.y > sy1) continue;
      if (b.y - a.y < 1e-15) {
        xlo = std::min({xlo, a.x, b.x});
        xhi = std::max({xhi, a.x, b.x});
        continue;
      }
      const double t0 = std::max(0.0, (sy0 - a.y) / (b.y - a.y));
      const double t1 = std::min(1.0, (sy1 - a.y) / (b.y - a.y));
      const double xa = a.x + t0 * (b.x - a.x), xb = a.x + t1 * (b.x - a.x);
      xlo = std::min({xlo, xa, xb});
      xhi = std::max({xhi, xa, xb});
    }
    if (xlo > xhi) continue;
    const int c0 = std::max(0, static_cast<int>(std::floor((xlo - origin_.x) / cell_m_)));
    const int c1 = std::min(nx_ - 1, static_cast<int>(std::floor((xhi - origin_.x) / cell_m_)));
    for (int c = c0; c <= c1; ++c) cells->push_back(Cell(c, r));
  }
}

bool ConvexOverlap(const std::vector<Point2>& a, const std::vector<Point2>& b) {
  return !SeparatedByEdgesOf(a, b) && !SeparatedByEdgesOf(b, a);
}

bool ConvexCircleOverlap(const std::vector<Point2>& poly, Point2 c, double r) {
  // Inside, or closer than r to an edge.
  const std::size_t n = poly.size();
  bool inside = true;
  double area = 0;
  for (std::size_t i = 0; i < n; ++i) area += Cross(poly[i], poly[(i + 1) % n]);
  const double sign = area >= 0 ? 1 : -1;
  for (std::size_t i = 0; i < n; ++i) {
    const Point2 a = poly[i], b = poly[(i + 1) % n];
    if (sign * Cross(b - a, c - a) < 0) inside = false;
    const Point2 e = b - a;
    const double t = std::clamp(Dot(c - a, e) / std::max(1e-300, SquaredNorm(e)), 0.0, 1.0);
    if (SquaredNorm(c - (a + t * e)) < r * r) return true;
  }
  return inside;
}

}  // namespace floornav::sim::internal
