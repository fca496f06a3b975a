// The reference renderer: per pixel, the floor, every candidate primitive of its tile (every
// primitive of the scene for RenderBruteForce), every light; shaded with the scalar texture
// and lighting formulas. The fast renderer (fast_renderer.cc) is checked against it.
#include <algorithm>
#include <array>
#include <cmath>

#include "floornav/sim/internal/render_intersect.h"
#include "floornav/sim/internal/render_textures.h"
#include "floornav/sim/internal/renderer_impl.h"

namespace floornav::sim {

using internal::Circle;
using internal::DegToRadF;
using internal::Hit;
using internal::kTile;
using internal::LightF;
using internal::PixelRay;
using internal::Shade;
using internal::TileInfo;

// Per-frame constants: the camera (world frame), the world's bounds and the lighting.
struct Renderer::Impl::ReferenceFrame {
  Point2 cam_xy;
  double yaw = 0;
  float cx = 0, cy = 0, cz = 0, rc = 1, rs = 0, max_range2 = 0;
  float bx0 = 0, by0 = 0, bx1 = 0, by1 = 0;
  float ambient = 0, darkening = 0, dark_inv = 1, exposure = 1;
  const std::vector<Point2>* persons = nullptr;
};

// The primitives a tile's pixels test: static prisms and circles by id, people by index.
struct Renderer::Impl::ReferenceCandidates {
  std::vector<std::uint32_t> stamp;  // per primitive, the last tile that gathered it
  std::uint32_t tile_stamp = 0;
  std::vector<int> prisms, circles, people;
  std::vector<int> cells;
};

RenderOutput Renderer::Impl::RenderReference(const Pose2& T_world_base, double time_s,
                                             const std::vector<Point2>& persons, bool brute) const {
  RenderOutput out;
  out.labels.create(height, width, CV_8UC1);
  out.depth_m.create(height, width, CV_32F);
  out.floor_xy_m.create(height, width, CV_32FC2);
  cv::Mat radiance(height, width, CV_8UC3);
  const double cyaw = std::cos(T_world_base.yaw_rad), syaw = std::sin(T_world_base.yaw_rad);
  ReferenceFrame f;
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
  f.ambient = static_cast<float>(world.lighting.ambient);
  f.darkening = static_cast<float>(world.lighting.base_darkening);
  f.dark_inv = 1.0f / static_cast<float>(world.lighting.base_darkening_m);
  f.exposure = static_cast<float>(options.exposure);
  f.persons = &persons;

  ReferenceCandidates c;
  c.stamp.assign(scene.prisms.size() + scene.circles.size(), 0);
  if (brute) {
    for (std::size_t i = 0; i < scene.prisms.size(); ++i) c.prisms.push_back(static_cast<int>(i));
    for (std::size_t i = 0; i < scene.circles.size(); ++i) c.circles.push_back(static_cast<int>(i));
    for (std::size_t i = 0; i < persons.size(); ++i) c.people.push_back(static_cast<int>(i));
  }
  std::vector<int> spec_lights;
  for (int ty = 0; ty < tiles_y; ++ty) {
    for (int tx = 0; tx < tiles_x; ++tx) {
      const TileInfo& tile = tiles[static_cast<std::size_t>(ty) * tiles_x + tx];
      if (!brute) GatherReferenceCandidates(f, tile, &c);
      ReferenceSpecLights(f, tile, &spec_lights);
      const int u0 = tx * kTile, v0 = ty * kTile;
      const int u1 = std::min(width, u0 + kTile), v1 = std::min(height, v0 + kTile);
      for (int v = v0; v < v1; ++v) {
        std::uint8_t* lab = out.labels.ptr<std::uint8_t>(v);
        float* dep = out.depth_m.ptr<float>(v);
        float* fxy = out.floor_xy_m.ptr<float>(v);
        std::uint8_t* rad = radiance.ptr<std::uint8_t>(v);
        for (int u = u0; u < u1; ++u) {
          RenderReferencePixel(f, c, spec_lights, rays[static_cast<std::size_t>(v) * width + u], u,
                               lab, dep, fxy, rad);
        }
      }
    }
  }
  Finish(radiance, T_world_base, time_s, &out);
  return out;
}

// The primitives in the cells under the tile's view wedge (each once) and the people within
// the tile's range.
void Renderer::Impl::GatherReferenceCandidates(const ReferenceFrame& f, const TileInfo& tile,
                                               ReferenceCandidates* c) const {
  const std::size_t np = scene.prisms.size();
  ++c->tile_stamp;
  c->prisms.clear();
  c->circles.clear();
  c->people.clear();
  index.CellsInPolygon(TileRegion(tile, f.cam_xy, f.yaw), &c->cells);
  for (int cell : c->cells) {
    for (const std::int32_t* it = index.cell_begin(cell); it != index.cell_end(cell); ++it) {
      const std::int32_t id = *it;
      const std::size_t slot = id >= 0 ? static_cast<std::size_t>(id) : np + ~id;
      if (c->stamp[slot] == c->tile_stamp) continue;
      c->stamp[slot] = c->tile_stamp;
      if (id >= 0) {
        c->prisms.push_back(id);
      } else {
        c->circles.push_back(~id);
      }
    }
  }
  const auto& persons = *f.persons;
  for (std::size_t i = 0; i < persons.size(); ++i) {
    if (Distance(persons[i], f.cam_xy) - world.people[i].radius_m <= tile.range)
      c->people.push_back(static_cast<int>(i));
  }
}

// Lights whose floor highlight can fall in this tile. With M the light mirrored by the floor
// and P a floor point on the pixel ray d, the angle between the mirrored view ray and the
// light direction equals angle(d, PM) >= angle(d, CM) (exterior angle of the triangle C P M),
// so a highlight (cos > 0.9, 25.9 deg) needs angle(d, CM) < 25.9 deg: an exact cull with the
// tile's radius added.
void Renderer::Impl::ReferenceSpecLights(const ReferenceFrame& f, const TileInfo& tile,
                                         std::vector<int>* spec_lights) const {
  spec_lights->clear();
  if (scene.shades[0].gloss <= 0) return;
  const auto& lights = world.lighting.lights;
  const float wx = f.rc * tile.cdx - f.rs * tile.cdy, wy = f.rs * tile.cdx + f.rc * tile.cdy;
  const float cos_lim = std::cos(
      std::min(3.1f, DegToRadF(25.9f) + std::acos(std::clamp(tile.cos_radius, -1.0f, 1.0f))));
  for (std::size_t li = 0; li < lights.size(); ++li) {
    const float mx = static_cast<float>(lights[li].position.x) - f.cx;
    const float my = static_cast<float>(lights[li].position.y) - f.cy;
    const float mz = -static_cast<float>(lights[li].height_m) - f.cz;
    const float mn = std::sqrt(mx * mx + my * my + mz * mz);
    if ((mx * wx + my * wy + mz * tile.cdz) / mn >= cos_lim)
      spec_lights->push_back(static_cast<int>(li));
  }
}

// The nearest hit of the world-frame ray d from the camera: the floor (inside the world and
// the range), then every candidate; hits beyond the range become kind 0.
Hit Renderer::Impl::TraceReference(const ReferenceFrame& f, const ReferenceCandidates& c, float dx,
                                   float dy, float dz) const {
  const float cx = f.cx, cy = f.cy, cz = f.cz;
  const auto& persons = *f.persons;
  Hit hit;
  if (dz < 0) {
    const float t = -cz / dz;
    const float px = cx + t * dx, py = cy + t * dy;
    const float hx = px - cx, hy = py - cy;
    if (px >= f.bx0 && px <= f.bx1 && py >= f.by0 && py <= f.by1 &&
        hx * hx + hy * hy <= f.max_range2) {
      hit.t = t;
      hit.kind = 1;
      hit.nz = 1;
    } else {
      hit.t = t;  // nothing under the floor is visible either
      hit.kind = 0;
    }
  }
  const float inv_dz = dz != 0.0f ? 1.0f / dz : 0.0f;
  for (int id : c.prisms)
    internal::IntersectPrism(fprisms[id], id, cx, cy, cz, dx, dy, dz, inv_dz, &hit);
  for (int id : c.circles) {
    const Circle& ci = scene.circles[id];
    internal::IntersectCircle(static_cast<float>(ci.c.x), static_cast<float>(ci.c.y),
                              static_cast<float>(ci.r), static_cast<float>(ci.zmin),
                              static_cast<float>(ci.zmax), 3, id, cx, cy, cz, dx, dy, dz, &hit);
  }
  for (int id : c.people) {
    const Person& p = world.people[id];
    internal::IntersectCircle(static_cast<float>(persons[id].x), static_cast<float>(persons[id].y),
                              static_cast<float>(p.radius_m), 0.0f, static_cast<float>(p.height_m),
                              4, id, cx, cy, cz, dx, dy, dz, &hit);
  }
  if (hit.kind >= 2) {
    const float hx = hit.t * dx, hy = hit.t * dy;
    if (hx * hx + hy * hy > f.max_range2) hit.kind = 0;
  }
  return hit;
}

// Pixel u of a row: its ray r (base frame), label, depth, floor point and colour.
void Renderer::Impl::RenderReferencePixel(const ReferenceFrame& f, const ReferenceCandidates& c,
                                          const std::vector<int>& spec_lights, const PixelRay& r,
                                          int u, std::uint8_t* lab, float* dep, float* fxy,
                                          std::uint8_t* rad) const {
  const float dx = f.rc * r.dx - f.rs * r.dy, dy = f.rs * r.dx + f.rc * r.dy, dz = r.dz;
  const Hit hit = TraceReference(f, c, dx, dy, dz);
  const int i3 = 3 * u;
  if (hit.kind == 0) {
    lab[u] = kLabelBeyond;
    dep[u] = 0;
    fxy[2 * u] = fxy[2 * u + 1] = 0;
    rad[i3] = 70;
    rad[i3 + 1] = 62;
    rad[i3 + 2] = 58;
    return;
  }
  const float px = f.cx + hit.t * dx, py = f.cy + hit.t * dy, pz = f.cz + hit.t * dz;
  dep[u] = hit.t;
  if (hit.kind == 1) {
    lab[u] = kLabelFloor;
    fxy[2 * u] = px;
    fxy[2 * u + 1] = py;
  } else {
    lab[u] = kLabelObstacle;
    fxy[2 * u] = fxy[2 * u + 1] = 0;
  }
  const ReferenceSurface s = ReferenceSurfaceAt(f, hit, px, py, pz);
  bool grout = false;
  const float tex = internal::Texture(*s.shade, s.s_coord, s.t_coord, &grout);
  const std::array<float, 3>& base = grout ? s.shade->grout_bgr : s.shade->bgr;
  std::array<float, 3> color = {base[0] * tex, base[1] * tex, base[2] * tex};
  if (hit.kind == 1) BlendFloorSquares(hit, px, py, dx, dy, dz, &color);
  float light = f.ambient;
  float spec = 0;
  if (hit.kind == 1) {
    light = s.floor_light;
    if (s.shade->gloss > 0 && !spec_lights.empty())
      spec = FloorHighlight(*s.shade, spec_lights, px, py, dx, dy, dz);
  } else {
    for (const LightF& L : flights) {
      const float lx = L.x - px, ly = L.y - py, lz = L.z - pz;
      const float cosi_d = lx * hit.nx + ly * hit.ny + lz * hit.nz;
      if (cosi_d <= 0) continue;
      const float d2 = lx * lx + ly * ly + lz * lz;
      light += L.intensity / (1.0f + d2 * L.inv_falloff2) * cosi_d / std::sqrt(d2);
    }
  }
  const float gain = light * s.occlusion * f.exposure;
  const float specular = spec * s.occlusion * f.exposure;
  for (int ch = 0; ch < 3; ++ch) {
    const float lin = color[ch] * gain + specular;
    const int idx = std::clamp(static_cast<int>(lin * (4096.0f / 1.25f)), 0, 4095);
    rad[i3 + ch] = gamma_lut[idx];
  }
}

// The material, texture coordinates and darkening of a hit at P: the floor with its light map
// and the darkening around people's feet; an obstacle's top (world x, y) or side (along the
// face, height) with the darkening near the floor.
Renderer::Impl::ReferenceSurface Renderer::Impl::ReferenceSurfaceAt(const ReferenceFrame& f,
                                                                    const Hit& hit, float px,
                                                                    float py, float pz) const {
  ReferenceSurface s;
  if (hit.kind == 1) {
    const auto& persons = *f.persons;
    s.shade = &scene.shades[0];
    s.s_coord = px;
    s.t_coord = py;
    s.floor_light = FloorLightAt(px, py);
    for (std::size_t i = 0; i < persons.size(); ++i) {
      const float ex = px - static_cast<float>(persons[i].x);
      const float ey = py - static_cast<float>(persons[i].y);
      const float rr = static_cast<float>(world.people[i].radius_m);
      const float reach = rr + 6.0f / f.dark_inv;
      if (ex * ex + ey * ey > reach * reach) continue;
      const float d = std::max(0.0f, std::sqrt(ex * ex + ey * ey) - rr);
      s.occlusion = std::min(s.occlusion, 1.0f - f.darkening * std::exp(-d * f.dark_inv));
    }
    return s;
  }
  s.shade = hit.kind == 4   ? &person_shades[hit.id]
            : hit.kind == 2 ? &scene.shades[scene.prisms[hit.id].shade]
                            : &scene.shades[scene.circles[hit.id].shade];
  if (hit.nz != 0) {
    s.s_coord = px;
    s.t_coord = py;
  } else {
    s.s_coord = -hit.ny * px + hit.nx * py;
    s.t_coord = pz;
    if (pz * f.dark_inv < 6.0f) s.occlusion = 1.0f - f.darkening * std::exp(-pz * f.dark_inv);
  }
  return s;
}

// Blends the floor squares around floor point P into its colour, anti-aliased over the
// pixel's footprint (ray d, depth hit.t).
void Renderer::Impl::BlendFloorSquares(const Hit& hit, float px, float py, float dx, float dy,
                                       float dz, std::array<float, 3>* color) const {
  for (const auto& sq : world.floor_squares) {
    const float qx = px - static_cast<float>(sq.pose.x);
    const float qy = py - static_cast<float>(sq.pose.y);
    const float half = static_cast<float>(sq.side_m / 2);
    if (std::abs(qx) > half * 1.5f + 0.05f || std::abs(qy) > half * 1.5f + 0.05f) continue;
    const float ca = static_cast<float>(std::cos(sq.pose.yaw_rad));
    const float sa = static_cast<float>(std::sin(sq.pose.yaw_rad));
    const float lx = ca * qx + sa * qy, ly = -sa * qx + ca * qy;
    // Signed distance inside the square and the pixel's footprint on the floor.
    const float inside = half - std::max(std::abs(lx), std::abs(ly));
    const float norm = std::sqrt(dx * dx + dy * dy + dz * dz);
    const float foot = hit.t * norm * norm / (fx * std::max(1e-3f, -dz));
    const float cover = std::clamp(0.5f + inside / std::max(1e-5f, foot), 0.0f, 1.0f);
    if (cover <= 0) continue;
    const float sb = std::pow(sq.color_rgb[2] / 255.0f, 2.2f);
    const float sg = std::pow(sq.color_rgb[1] / 255.0f, 2.2f);
    const float sr = std::pow(sq.color_rgb[0] / 255.0f, 2.2f);
    const std::array<float, 3> c = *color;
    *color = {c[0] + cover * (sb - c[0]), c[1] + cover * (sg - c[1]), c[2] + cover * (sr - c[2])};
  }
}

// Phong highlight of the spec_lights on the glossy floor at P, seen along d: the view ray
// mirrored by the floor against the direction to the light; (r . l)^32, rejected without a
// square root when r . l < 0.9.
float Renderer::Impl::FloorHighlight(const Shade& sh, const std::vector<int>& spec_lights, float px,
                                     float py, float dx, float dy, float dz) const {
  float spec = 0;
  const float vnorm = 1.0f / std::sqrt(dx * dx + dy * dy + dz * dz);
  const float rx = dx * vnorm, ry = dy * vnorm, rz = -dz * vnorm;
  for (int li : spec_lights) {
    const LightF& L = flights[li];
    const float lx = L.x - px, ly = L.y - py, lz = L.z;
    const float dot = rx * lx + ry * ly + rz * lz;
    if (dot <= 0) continue;
    const float d2 = lx * lx + ly * ly + lz * lz;
    if (dot * dot < 0.81f * d2) continue;
    const float cosr = dot / std::sqrt(d2);
    float p = cosr * cosr;  // cosr^32
    p *= p;
    p *= p;
    p *= p;
    p *= p;
    spec += sh.gloss * L.intensity / (1.0f + d2 * L.inv_falloff2) * p;
  }
  return spec;
}

// Bilinear lookup of the light map (clamped at its border).
float Renderer::Impl::FloorLightAt(float x, float y) const {
  const float fx = (x - static_cast<float>(dist_origin.x)) / static_cast<float>(dist_res) - 0.5f;
  const float fy = (y - static_cast<float>(dist_origin.y)) / static_cast<float>(dist_res) - 0.5f;
  const float cx = std::clamp(fx, 0.0f, static_cast<float>(light_map.cols - 1) - 1e-3f);
  const float cy = std::clamp(fy, 0.0f, static_cast<float>(light_map.rows - 1) - 1e-3f);
  const int ix = std::min(static_cast<int>(cx), light_map.cols - 2 < 0 ? 0 : light_map.cols - 2);
  const int iy = std::min(static_cast<int>(cy), light_map.rows - 2 < 0 ? 0 : light_map.rows - 2);
  const float tx = cx - ix, ty = cy - iy;
  const float* r0 = light_map.ptr<float>(iy);
  const float* r1 = light_map.ptr<float>(std::min(iy + 1, light_map.rows - 1));
  const int ix1 = std::min(ix + 1, light_map.cols - 1);
  const float a = r0[ix] + (r0[ix1] - r0[ix]) * tx;
  const float b = r1[ix] + (r1[ix1] - r1[ix]) * tx;
  return a + (b - a) * ty;
}

}  // namespace floornav::sim
