// The static scene as primitives plus a uniform 2D grid index (renderer, sonar, collisions).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "floornav/core/geometry.h"
#include "floornav/sim/world.h"

namespace floornav::sim::internal {

// Shading data of a material, precomputed.
struct Shade {
  std::array<float, 3> bgr{};  // base colour, linear 0..1 (B, G, R)
  std::array<float, 3> grout_bgr{};
  int texture = 0;  // TextureKind
  float scale_m = 0.3f;
  float contrast = 0.1f;
  float grout_width_m = 0.006f;
  float gloss = 0.0f;
};
enum TextureKind { kPlain = 0, kSpeckle = 1, kCarpet = 2, kTiles = 3, kPlanks = 4 };
int TextureKindFromName(const std::string& name);  // -1 when unknown
Shade MakeShade(const Material& m);

// A vertical prism with a convex counter-clockwise footprint between zmin and zmax.
struct Prism {
  std::vector<Point2> poly;
  std::vector<Point2> normals;  // outward unit normal of edge i (poly[i] -> poly[i+1])
  std::vector<double> offsets;  // normal . p <= offset inside
  double zmin = 0, zmax = 0;
  int shade = 0;
  Point2 lo, hi;  // bounding box
};
struct Circle {
  Point2 c;
  double r = 0;
  double zmin = 0, zmax = 0;
  int shade = 0;
};

Prism MakePrism(std::vector<Point2> poly, double zmin, double zmax, int shade);

struct Scene {
  std::vector<Shade> shades;
  std::vector<Prism> prisms;
  std::vector<Circle> circles;
  Point2 bounds_min, bounds_max;
};
// Walls, boxes, cylinders, tables (top + legs) and grid walls as primitives.
Scene BuildScene(const World& world);

// A uniform grid over the bounds; each cell lists the primitives overlapping it
// (ids: prisms as-is, circles as ~id, i.e. negative).
class GridIndex {
 public:
  GridIndex() = default;
  GridIndex(const Scene& scene, double cell_m);
  double cell_m() const { return cell_m_; }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  Point2 origin() const { return origin_; }
  // Ids in cell (ix, iy); empty outside.
  const std::int32_t* begin(int ix, int iy) const { return ids_.data() + start_[Cell(ix, iy)]; }
  const std::int32_t* end(int ix, int iy) const { return ids_.data() + start_[Cell(ix, iy) + 1]; }
  bool Inside(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < nx_ && iy < ny_; }
  // Calls f(id) for every id in cells overlapping the convex polygon (duplicates possible).
  template <class F>
  void ForEachInPolygon(const std::vector<Point2>& poly, F&& f) const;
  // Cells (ix, iy) overlapping the convex polygon.
  void CellsInPolygon(const std::vector<Point2>& poly, std::vector<int>* cells) const;
  const std::int32_t* cell_begin(int cell) const { return ids_.data() + start_[cell]; }
  const std::int32_t* cell_end(int cell) const { return ids_.data() + start_[cell + 1]; }

 private:
  int Cell(int ix, int iy) const { return iy * nx_ + ix; }
  double cell_m_ = 1.0;
  int nx_ = 0, ny_ = 0;
  Point2 origin_;
  std::vector<std::int32_t> start_;
  std::vector<std::int32_t> ids_;
};

template <class F>
void GridIndex::ForEachInPolygon(const std::vector<Point2>& poly, F&& f) const {
  std::vector<int> cells;
  CellsInPolygon(poly, &cells);
  for (int c : cells) {
    for (const std::int32_t* it = cell_begin(c); it != cell_end(c); ++it) f(*it);
  }
}

// Convex polygon vs convex polygon (separating axes) and vs circle.
bool ConvexOverlap(const std::vector<Point2>& a, const std::vector<Point2>& b);
bool ConvexCircleOverlap(const std::vector<Point2>& poly, Point2 c, double r);

}  // namespace floornav::sim::internal
