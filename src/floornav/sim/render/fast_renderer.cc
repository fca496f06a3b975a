// The fast renderer. The same arithmetic as RenderReference for every hit and shade (so the
// output is the same but for exact ties between primitives), with the work culled:
//  - per tile, candidates carry camera-relative constants and a lower bound of the depth t at
//    which any ray of the tile can reach them; sorted by it, a pixel stops at the first
//    candidate beyond its nearest hit so far (usually the floor): near floor pixels test
//    nothing; a pinhole tile row whose ray fan clears every such candidate is all floor
//    (RowMissesCandidates);
//  - the floor is shaded after the geometry of each row of tiles, in runs of floor pixels
//    (ShadeFloorChunk, floor_shading.cc): each light's highlight only over the columns of a
//    row that can reach its rectangle and lie in its view cone (MakeFloorFrame), people's
//    foot darkening and floor squares only in runs near them;
//  - obstacle pixels are lit per tile in one pass per light (ShadeObstacles).
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

#include "floornav/sim/internal/render_intersect.h"
#include "floornav/sim/internal/render_shading.h"
#include "floornav/sim/internal/render_textures.h"
#include "floornav/sim/internal/renderer_impl.h"

namespace floornav::sim {

using internal::AddDiffuse;
using internal::CandCircle;
using internal::CandPrism;
using internal::Circle;
using internal::FloorSpan;
using internal::Hit;
using internal::IntersectCandCircle;
using internal::IntersectCandPrism;
using internal::kTile;
using internal::LightF;
using internal::ObstacleIndices;
using internal::PixelRay;
using internal::PlainNoise;
using internal::PrismF;
using internal::Shade;
using internal::ShadeBatch;
using internal::Texture;
using internal::TileInfo;

namespace {

// Whether no ray of a pinhole row segment can meet a candidate before the floor (depth t).
// The rays' horizontal paths up to the floor fill the triangle camera, P0, P1 (the floor
// points of the segment's ends, camera-relative, fan = {P0, P1}); a candidate reachable
// before t (lb <= t) is cleared when one of its edges has the whole triangle outside, 0.1 mm
// to spare (a circle: its bounding square).
bool RowMissesCandidates(const std::array<float, 4>& fan, float t, const CandPrism* pbeg,
                         const CandPrism* pend, const CandCircle* cbeg, const CandCircle* cend) {
  constexpr float kMargin = 1e-4f;
  for (const CandPrism* c = pbeg; c != pend && c->lb <= t; ++c) {
    bool separated = false;
    for (int i = 0; i < 4 && !separated; ++i) {
      // Outside edge i: n . X > num (X camera-relative); the camera is one vertex.
      separated = c->num[i] < -kMargin &&
                  c->nx[i] * fan[0] + c->ny[i] * fan[1] > c->num[i] + kMargin &&
                  c->nx[i] * fan[2] + c->ny[i] * fan[3] > c->num[i] + kMargin;
    }
    if (!separated) return false;
  }
  for (const CandCircle* c = cbeg; c != cend && c->lb <= t; ++c) {
    // The centre is at -o from the camera; the square's sides at -o +- r.
    const float r = std::sqrt(c->r2) + kMargin;
    const float lo_x = -c->ox - r, hi_x = -c->ox + r, lo_y = -c->oy - r, hi_y = -c->oy + r;
    const float x_min = std::min({0.0f, fan[0], fan[2]}), x_max = std::max({0.0f, fan[0], fan[2]});
    const float y_min = std::min({0.0f, fan[1], fan[3]}), y_max = std::max({0.0f, fan[1], fan[3]});
    if (x_max >= lo_x && x_min <= hi_x && y_max >= lo_y && y_min <= hi_y) return false;
  }
  return true;
}

}  // namespace

// Per-frame constants: the camera (world frame) and the world's bounds.
struct Renderer::Impl::FastFrame {
  Point2 cam_xy;
  double yaw = 0;
  float cx = 0, cy = 0, cz = 0, rc = 1, rs = 0, max_range2 = 0;
  float bx0 = 0, by0 = 0, bx1 = 0, by1 = 0;
  const std::vector<Point2>* persons = nullptr;
};

// A tile's candidates, each sorted by its depth lower bound.
struct Renderer::Impl::FastCandidates {
  std::vector<std::uint32_t> stamp;  // per primitive, the last tile that gathered it
  std::uint32_t tile_stamp = 0;
  std::vector<CandPrism> prisms;
  std::vector<CandCircle> circles;
  std::vector<int> cells;
};

RenderOutput Renderer::Impl::RenderFast(const Pose2& T_world_base, double time_s,
                                        const std::vector<Point2>& persons) const {
  RenderOutput out;
  out.labels = Acquire(height, width, CV_8UC1);
  out.depth_m = Acquire(height, width, CV_32F);
  out.floor_xy_m = Acquire(height, width, CV_32FC2);
  cv::Mat radiance = Acquire(height, width, CV_8UC3);
  const double cyaw = std::cos(T_world_base.yaw_rad), syaw = std::sin(T_world_base.yaw_rad);
  FastFrame f;
  f.cam_xy = T_world_base * Point2{cam_base.x(), cam_base.y()};
  f.yaw = T_world_base.yaw_rad;
  f.cx = static_cast<float>(f.cam_xy.x);
  f.cy = static_cast<float>(f.cam_xy.y);
  f.cz = static_cast<float>(cam_base.z());
  f.rc = static_cast<float>(cyaw);
  f.rs = static_cast<float>(syaw);
  f.max_range2 = static_cast<float>(options.max_range_m * options.max_range_m);
  f.bx0 = static_cast<float>(world.bounds_min.x);
  f.by0 = static_cast<float>(world.bounds_min.y);
  f.bx1 = static_cast<float>(world.bounds_max.x);
  f.by1 = static_cast<float>(world.bounds_max.y);
  f.persons = &persons;

  FastCandidates c;
  c.stamp.assign(scene.prisms.size() + scene.circles.size(), 0);
  const FloorFrame floor = MakeFloorFrame(f.cx, f.cy, f.cz, f.rc, f.rs, persons);
  auto run = std::make_unique<ShadeBatch>();
  auto obstacles = std::make_unique<ShadeBatch>();  // of the current tile
  for (int ty = 0; ty < tiles_y; ++ty) {
    for (int tx = 0; tx < tiles_x; ++tx) {
      const TileInfo& tile = tiles[static_cast<std::size_t>(ty) * tiles_x + tx];
      GatherFastCandidates(f, tile, &c);
      int n_obstacles = 0;
      const int u0 = tx * kTile, v0 = ty * kTile;
      const int u1 = std::min(width, u0 + kTile), v1 = std::min(height, v0 + kTile);
      for (int v = v0; v < v1; ++v)
        RenderFastRow(f, c, v, u0, u1, out, radiance, obstacles.get(), &n_obstacles);
      ShadeObstacles(obstacles.get(), n_obstacles, floor.exposure_q);
    }
    // The floor of this row of tiles, now that its labels and floor points are known.
    for (int v = ty * kTile; v < std::min(height, (ty + 1) * kTile); ++v)
      ShadeFloorRow(floor, v, out, radiance, *run);
  }
  Finish(radiance, T_world_base, time_s, &out);
  return out;
}

// The primitives in the cells under the tile's view wedge (each once) and the people within
// the tile's range, with camera-relative constants, sorted by their depth lower bound.
void Renderer::Impl::GatherFastCandidates(const FastFrame& f, const TileInfo& tile,
                                          FastCandidates* c) const {
  const std::size_t np = scene.prisms.size();
  const float cx = f.cx, cy = f.cy, cz = f.cz;
  ++c->tile_stamp;
  c->prisms.clear();
  c->circles.clear();
  const std::vector<Point2> region = TileRegion(tile, f.cam_xy, f.yaw);
  index.CellsInPolygon(region, &c->cells);
  const float lb_scale = (1.0f - 1e-3f) / tile.max_hor;
  for (int cell : c->cells) {
    for (const std::int32_t* it = index.cell_begin(cell); it != index.cell_end(cell); ++it) {
      const std::int32_t id = *it;
      const std::size_t slot = id >= 0 ? static_cast<std::size_t>(id) : np + ~id;
      if (c->stamp[slot] == c->tile_stamp) continue;
      c->stamp[slot] = c->tile_stamp;
      if (id >= 0) {
        const PrismF& p = fprisms[id];
        CandPrism cand;
        cand.z0 = p.zmin - cz;
        cand.z1 = p.zmax - cz;
        float outside = 0;  // max signed distance outside an edge <= the distance
        for (int i = 0; i < 4; ++i) {
          cand.nx[i] = p.nx[i];
          cand.ny[i] = p.ny[i];
          cand.num[i] = p.off[i] - (p.nx[i] * cx + p.ny[i] * cy);
          outside = std::max(outside, -cand.num[i]);
        }
        cand.lb = outside * lb_scale;
        cand.id = id;
        c->prisms.push_back(cand);
      } else {
        const Circle& ci = scene.circles[~id];
        c->circles.push_back(
            internal::MakeCandCircle(static_cast<float>(ci.c.x), static_cast<float>(ci.c.y),
                                     static_cast<float>(ci.r), static_cast<float>(ci.zmin),
                                     static_cast<float>(ci.zmax), 3, ~id, cx, cy, cz, lb_scale));
      }
    }
  }
  const auto& persons = *f.persons;
  for (std::size_t i = 0; i < persons.size(); ++i) {
    if (Distance(persons[i], f.cam_xy) - world.people[i].radius_m <= tile.range) {
      const Person& p = world.people[i];
      c->circles.push_back(internal::MakeCandCircle(
          static_cast<float>(persons[i].x), static_cast<float>(persons[i].y),
          static_cast<float>(p.radius_m), 0.0f, static_cast<float>(p.height_m), 4,
          static_cast<int>(i), cx, cy, cz, lb_scale));
    }
  }
  std::sort(c->prisms.begin(), c->prisms.end(),
            [](const CandPrism& a, const CandPrism& b) { return a.lb < b.lb; });
  std::sort(c->circles.begin(), c->circles.end(),
            [](const CandCircle& a, const CandCircle& b) { return a.lb < b.lb; });
}

// Columns [u0, u1) of row v: labels, depths and floor points; obstacle pixels recorded into
// `obstacles` (shaded per tile), floor pixels left for ShadeFloorRow.
void Renderer::Impl::RenderFastRow(const FastFrame& f, const FastCandidates& c, int v, int u0,
                                   int u1, RenderOutput& out, cv::Mat& radiance,
                                   ShadeBatch* obstacles, int* n_obstacles) const {
  const float cx = f.cx, cy = f.cy, cz = f.cz, rc = f.rc, rs = f.rs;
  const float max_range2 = f.max_range2;
  const float bx0 = f.bx0, by0 = f.by0, bx1 = f.bx1, by1 = f.by1;
  const CandPrism* const pbeg = c.prisms.data();
  const CandPrism* const pend = pbeg + c.prisms.size();
  const CandCircle* const cbeg = c.circles.data();
  const CandCircle* const cend = cbeg + c.circles.size();
  std::uint8_t* lab = out.labels.ptr<std::uint8_t>(v);
  float* dep = out.depth_m.ptr<float>(v);
  float* fxy = out.floor_xy_m.ptr<float>(v);
  std::uint8_t* rad = radiance.ptr<std::uint8_t>(v);
  const PixelRay* ray_row = rays.data() + static_cast<std::size_t>(v) * width;
  // Without distortion a row's rays are affine in u (and share dz): d = a + u * b.
  const PixelRay& ra = row_rays[v];
  const float ax = rc * ra.dx - rs * ra.dy, ay = rs * ra.dx + rc * ra.dy;
  const float bx = rc * ray_du.dx - rs * ray_du.dy, by = rs * ray_du.dx + rc * ray_du.dy;
  // A row of floor: the whole row segment meets the floor at one depth t; when no
  // candidate can be reached before t and both ends (so, by convexity, all) of the
  // floor segment are inside the world and the range, every pixel is floor.
  if (affine_rays && ra.dz < 0) {
    const float t = -cz / ra.dz;
    auto floor_inside = [&](int u) {
      const float fu = static_cast<float>(u);
      const float px = cx + t * (ax + fu * bx), py = cy + t * (ay + fu * by);
      const float hx = px - cx, hy = py - cy;
      return px >= bx0 && px <= bx1 && py >= by0 && py <= by1 && hx * hx + hy * hy <= max_range2;
    };
    const std::array<float, 4> fan = {t * (ax + u0 * bx), t * (ay + u0 * by),
                                      t * (ax + (u1 - 1) * bx), t * (ay + (u1 - 1) * by)};
    if (RowMissesCandidates(fan, t, pbeg, pend, cbeg, cend) && floor_inside(u0) &&
        floor_inside(u1 - 1)) {
      FloorSpan(u0, u1, t, cx, cy, ax, ay, bx, by, lab, dep, fxy);
      return;
    }
  }
  // Pinhole rows share dz: the floor depth and 1 / dz once per row.
  const float row_t = -cz / ra.dz, row_inv_dz = ra.dz != 0.0f ? 1.0f / ra.dz : 0.0f;
  for (int u = u0; u < u1; ++u) {
    float dx, dy, dz, inv_dz;
    if (affine_rays) {
      const float fu = static_cast<float>(u);
      dx = ax + fu * bx;
      dy = ay + fu * by;
      dz = ra.dz;
      inv_dz = row_inv_dz;
    } else {
      const PixelRay& r = ray_row[u];
      dx = rc * r.dx - rs * r.dy;
      dy = rs * r.dx + rc * r.dy;
      dz = r.dz;
      inv_dz = dz != 0.0f ? 1.0f / dz : 0.0f;
    }
    Hit hit;
    if (dz < 0) {
      const float t = affine_rays ? row_t : -cz / dz;
      const float px = cx + t * dx, py = cy + t * dy;
      const float hx = px - cx, hy = py - cy;
      hit.t = t;  // nothing under the floor is visible either
      // Non-short-circuit: the branches would be mispredicted along world borders.
      const bool inside =
          (px >= bx0) & (px <= bx1) & (py >= by0) & (py <= by1) & (hx * hx + hy * hy <= max_range2);
      hit.kind = inside ? 1 : 0;
      hit.nz = inside ? 1.0f : 0.0f;
    }
    if (pbeg != pend && pbeg->lb <= hit.t) {
      for (const CandPrism* c = pbeg; c != pend && c->lb <= hit.t; ++c)
        IntersectCandPrism(*c, dx, dy, dz, inv_dz, &hit);
    }
    if (cbeg != cend && cbeg->lb <= hit.t) {
      const float a = dx * dx + dy * dy;
      for (const CandCircle* c = cbeg; c != cend && c->lb <= hit.t; ++c)
        IntersectCandCircle(*c, dx, dy, dz, a, &hit);
    }
    if (hit.kind >= 2) {
      const float hx = hit.t * dx, hy = hit.t * dy;
      if (hx * hx + hy * hy > max_range2) hit.kind = 0;
    }
    const int i3 = 3 * u;
    if (hit.kind == 0) {
      lab[u] = kLabelBeyond;
      dep[u] = 0;
      fxy[2 * u] = fxy[2 * u + 1] = 0;
      rad[i3] = 70;
      rad[i3 + 1] = 62;
      rad[i3 + 2] = 58;
      continue;
    }
    const float px = cx + hit.t * dx, py = cy + hit.t * dy, pz = cz + hit.t * dz;
    dep[u] = hit.t;
    if (hit.kind == 1) {  // shaded with its row (ShadeFloorRow)
      lab[u] = kLabelFloor;
      fxy[2 * u] = px;
      fxy[2 * u + 1] = py;
      continue;
    }
    lab[u] = kLabelObstacle;
    fxy[2 * u] = fxy[2 * u + 1] = 0;
    AddObstaclePixel(hit, px, py, pz, rad + i3, obstacles, n_obstacles);
  }
}

// Records an obstacle pixel for ShadeObstacles: its point, normal, texture colour (plain
// textures later, in one pass) and the darkening near the floor.
void Renderer::Impl::AddObstaclePixel(const Hit& hit, float px, float py, float pz,
                                      std::uint8_t* out, ShadeBatch* b, int* n) const {
  const int i = (*n)++;
  const Shade* sh = hit.kind == 4   ? &person_shades[hit.id]
                    : hit.kind == 2 ? &scene.shades[scene.prisms[hit.id].shade]
                                    : &scene.shades[scene.circles[hit.id].shade];
  b->px[i] = px;
  b->py[i] = py;
  b->pz[i] = pz;
  b->nx[i] = hit.nx;
  b->ny[i] = hit.ny;
  b->nz[i] = hit.nz;
  b->out[i] = out;
  float s_coord, t_coord, occlusion = 1.0f;
  if (hit.nz != 0) {
    s_coord = px;
    t_coord = py;
  } else {
    s_coord = -hit.ny * px + hit.nx * py;
    t_coord = pz;
    if (pz * dark_inv_m < 6.0f) occlusion = 1.0f - darkening_f * std::exp(-pz * dark_inv_m);
  }
  b->occ[i] = occlusion;
  if (sh->texture == internal::kPlain) {
    b->c0[i] = sh->bgr[0];
    b->c1[i] = sh->bgr[1];
    b->c2[i] = sh->bgr[2];
    const int j = b->n_plain++;
    b->plain_idx[j] = i;
    b->plain_s[j] = s_coord;
    b->plain_t[j] = t_coord;
    b->plain_k[j] = sh->contrast;
    return;
  }
  bool grout = false;
  const float tex = Texture(*sh, s_coord, t_coord, &grout);
  const std::array<float, 3>& base = grout ? sh->grout_bgr : sh->bgr;
  b->c0[i] = base[0] * tex;
  b->c1[i] = base[1] * tex;
  b->c2[i] = base[2] * tex;
}

// Shades the n obstacle pixels recorded in b: plain texture, ambient + point lights (as in
// RenderReference), exposure, gamma.
void Renderer::Impl::ShadeObstacles(ShadeBatch* b, int n, float exposure_q) const {
  if (n == 0) return;
  PlainNoise(b->plain_s, b->plain_t, b->n_plain, b->plain_tex);
  for (int j = 0; j < b->n_plain; ++j) {
    const int i = b->plain_idx[j];
    const float tex = 1.0f + b->plain_k[j] * (b->plain_tex[j] - 0.5f);
    b->c0[i] *= tex;
    b->c1[i] *= tex;
    b->c2[i] *= tex;
  }
  b->n_plain = 0;
  std::fill(b->light, b->light + n, static_cast<float>(world.lighting.ambient));
  for (const LightF& L : flights) AddDiffuse(L, *b, n, b->light);
  ObstacleIndices(*b, n, exposure_q);
  for (int i = 0; i < n; ++i) {
    b->out[i][0] = gamma_lut[b->i0[i]];
    b->out[i][1] = gamma_lut[b->i1[i]];
    b->out[i][2] = gamma_lut[b->i2[i]];
  }
}

}  // namespace floornav::sim
