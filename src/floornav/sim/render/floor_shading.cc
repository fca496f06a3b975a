// The fast renderer's floor: the per-frame constants of its shading (where each light's
// highlight can fall, the columns of each row that can see it) and the shading of runs of
// floor pixels, one array pass per term (render/shading_kernels.cc).
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>

#include "floornav/sim/internal/render_intersect.h"
#include "floornav/sim/internal/render_shading.h"
#include "floornav/sim/internal/render_textures.h"
#include "floornav/sim/internal/renderer_impl.h"

namespace floornav::sim {

using internal::BoxRange;
using internal::FloorIndices;
using internal::FloorRunEnd;
using internal::FloorSquareF;
using internal::HighlightBox;
using internal::kRun;
using internal::LightF;
using internal::LightMapLookup;
using internal::LightMapView;
using internal::PixelRay;
using internal::Shade;
using internal::ShadeBatch;
using internal::SpeckleColour;
using internal::SplitXY;
using internal::Texture;

// The columns of row v whose ray d can see a highlight of the light mirrored by the floor at
// M: with C the camera, the angle between the reflected ray and the light direction equals
// angle(d, PM) >= angle(d, CM) (the exterior angle of the triangle C P M at P), so a
// highlight (cos >= 0.9, 25.84 deg) needs angle(d, CM) < 25.84 deg; tested here with 26.5
// deg and two columns of margin. d = a + u b along a pinhole row, so the condition
// (d . m)^2 >= cos^2 |d|^2 |m|^2, d . m > 0 holds on an interval of u (a quadratic).
std::pair<int, int> Renderer::Impl::ConeColumns(int v, float rc, float rs,
                                                const Eigen::Vector3d& m) const {
  const PixelRay& ra = row_rays[v];
  const Eigen::Vector3d a(rc * ra.dx - rs * ra.dy, rs * ra.dx + rc * ra.dy, ra.dz);
  const Eigen::Vector3d b(rc * ray_du.dx - rs * ray_du.dy, rs * ray_du.dx + rc * ray_du.dy, 0);
  const double c = std::cos(DegToRad(26.5));
  const double k = c * c * m.squaredNorm();
  const double A = a.dot(m), B = b.dot(m);
  const double qa = B * B - k * b.squaredNorm();
  const double qb = 2 * (A * B - k * a.dot(b));
  const double qc = A * A - k * a.squaredNorm();
  if (qa >= 0) return {0, width};  // the row's direction is inside the cone: no bound
  const double disc = qb * qb - 4 * qa * qc;
  if (disc < 0) return {0, 0};
  const double r = std::sqrt(disc);
  const double u0 = (-qb + r) / (2 * qa), u1 = (-qb - r) / (2 * qa);  // u0 <= u1 (qa < 0)
  if (A + B * 0.5 * (u0 + u1) <= 0) return {0, 0};                    // the cone behind the camera
  const double lo = std::clamp(std::floor(u0) - 2, 0.0, static_cast<double>(width));
  const double hi = std::clamp(std::ceil(u1) + 3, 0.0, static_cast<double>(width));
  return {static_cast<int>(lo), static_cast<int>(hi)};
}

// Highlight of light L on the floor, seen from the camera C: with C' the camera mirrored by
// the floor, the reflected ray of a floor point P runs along P - C', and a highlight needs
// angle(P - C', L - P) <= acos(0.9), i.e. the segment C'L seen from P under >= 154.16
// degrees. Such points lie within w = 0.1147 |C'L| of the segment; on the floor, inside the
// ellipse around the point S where C'L crosses the floor with semi-axes w / sin(elevation)
// along C'L and w across. Pixels outside the ellipse's rectangle skip the light: its
// highlight is exactly 0 there.
Renderer::Impl::FloorFrame Renderer::Impl::MakeFloorFrame(
    float cx, float cy, float cz, float rc, float rs, const std::vector<Point2>& persons) const {
  FloorFrame f;
  f.cx = cx;
  f.cy = cy;
  f.cz = cz;
  f.cz2 = cz * cz;
  f.rc = rc;
  f.rs = rs;
  // Exposure and the gamma table's scale in one factor.
  f.exposure_q = static_cast<float>(options.exposure) * (4096.0f / 1.25f);
  f.darkening = static_cast<float>(world.lighting.base_darkening);
  f.dark_inv = 1.0f / static_cast<float>(world.lighting.base_darkening_m);
  f.persons = &persons;
  const Shade& floor_shade = scene.shades[0];
  if (floor_shade.gloss <= 0) return f;
  for (const LightF& L : flights) {
    f.spec.push_back(
        {L.x, L.y, cz * L.z, L.z * L.z, floor_shade.gloss * L.intensity, L.inv_falloff2});
    const double mx = L.x - cx, my = L.y - cy, mz = L.z + cz;
    const double len = std::sqrt(mx * mx + my * my + mz * mz);
    HighlightBox b;
    b.w = 0.1147 * len * 1.02 + 1e-3;
    b.major = b.w * len / mz;
    const double hl = std::hypot(mx, my);
    b.e1 = hl > 1e-9 ? Point2{mx / hl, my / hl} : Point2{1, 0};
    b.e2 = {-b.e1.y, b.e1.x};
    b.s = {cx + cz / mz * mx, cy + cz / mz * my};
    const double ex = std::abs(b.e1.x) * b.major + std::abs(b.e2.x) * b.w;
    const double ey = std::abs(b.e1.y) * b.major + std::abs(b.e2.y) * b.w;
    b.lo = b.s - Point2{ex, ey};
    b.hi = b.s + Point2{ex, ey};
    f.boxes.push_back(b);
  }
  if (affine_rays) {
    f.cone.resize(static_cast<std::size_t>(height) * flights.size());
    for (int v = 0; v < height; ++v) {
      for (std::size_t li = 0; li < flights.size(); ++li) {
        const Eigen::Vector3d m(flights[li].x - cx, flights[li].y - cy, -flights[li].z - cz);
        f.cone[v * flights.size() + li] = ConeColumns(v, rc, rs, m);
      }
    }
  }
  return f;
}

// The world-frame ray of pixel (u, v), as the geometry pass computes it.
PixelRay Renderer::Impl::WorldRay(int u, int v, float rc, float rs) const {
  if (affine_rays) {
    const PixelRay& ra = row_rays[v];
    const float ax = rc * ra.dx - rs * ra.dy, ay = rs * ra.dx + rc * ra.dy;
    const float bx = rc * ray_du.dx - rs * ray_du.dy, by = rs * ray_du.dx + rc * ray_du.dy;
    const float fu = static_cast<float>(u);
    return {ax + fu * bx, ay + fu * by, ra.dz};
  }
  const PixelRay& r = rays[static_cast<std::size_t>(v) * width + u];
  return {rc * r.dx - rs * r.dy, rs * r.dx + rc * r.dy, r.dz};
}

LightMapView Renderer::Impl::LightMap() const {
  const int stride = static_cast<int>(lm_stride);
  return {lm_data,
          stride,
          light_map.rows >= 2 ? stride : 0,
          light_map.cols >= 2 ? 1 : 0,
          lm_inv_res,
          lm_off_x,
          lm_off_y,
          lm_max_x,
          lm_max_y,
          lm_last_ix,
          lm_last_iy};
}

// Shades the floor pixels of row v (labels, depths and floor points already written).
void Renderer::Impl::ShadeFloorRow(const FloorFrame& f, int v, const RenderOutput& out,
                                   cv::Mat& radiance, ShadeBatch& run) const {
  const std::uint8_t* lab = out.labels.ptr<std::uint8_t>(v);
  const float* dep = out.depth_m.ptr<float>(v);
  const float* fxy = out.floor_xy_m.ptr<float>(v);
  std::uint8_t* rad = radiance.ptr<std::uint8_t>(v);
  for (int u = 0; u < width;) {
    if (lab[u] != kLabelFloor) {
      ++u;
      continue;
    }
    const int e = FloorRunEnd(lab, u, std::min(width, u + kRun));
    ShadeFloorChunk(f, v, u, e - u, dep + u, fxy + 2 * u, rad + 3 * u, run);
    u = e;
  }
}

// Floor pixels u0 .. u0 + n - 1 of row v, all floor.
void Renderer::Impl::ShadeFloorChunk(const FloorFrame& f, int v, int u0, int n, const float* dep,
                                     const float* fxy, std::uint8_t* rad, ShadeBatch& run) const {
  SplitXY(fxy, n, run.px, run.py);
  // The chunk's bounding box: a pinhole row's floor points lie on a segment (to float
  // rounding, far below the margins the box is used with).
  float x0 = std::min(run.px[0], run.px[n - 1]), x1 = std::max(run.px[0], run.px[n - 1]);
  float y0 = std::min(run.py[0], run.py[n - 1]), y1 = std::max(run.py[0], run.py[n - 1]);
  for (int i = 1; !affine_rays && i + 1 < n; ++i) {
    x0 = std::min(x0, run.px[i]);
    x1 = std::max(x1, run.px[i]);
    y0 = std::min(y0, run.py[i]);
    y1 = std::max(y1, run.py[i]);
  }
  auto near_box = [&](float x, float y, float reach) {
    return x >= x0 - reach && x <= x1 + reach && y >= y0 - reach && y <= y1 + reach;
  };
  const Shade& floor_shade = scene.shades[0];
  if (floor_shade.texture == internal::kSpeckle) {
    SpeckleColour(run.px, run.py, n, 30.0f / floor_shade.scale_m, 2.0f * floor_shade.contrast,
                  floor_shade.bgr[0], floor_shade.bgr[1], floor_shade.bgr[2], run.c0, run.c1,
                  run.c2);
  } else {
    for (int i = 0; i < n; ++i) {
      bool grout = false;
      const float tex = Texture(floor_shade, run.px[i], run.py[i], &grout);
      const std::array<float, 3>& base = grout ? floor_shade.grout_bgr : floor_shade.bgr;
      run.c0[i] = base[0] * tex;
      run.c1[i] = base[1] * tex;
      run.c2[i] = base[2] * tex;
    }
  }
  for (const FloorSquareF& sq : fsquares) {
    if (near_box(sq.x, sq.y, sq.half * 1.5f + 0.06f)) AddSquare(f, sq, v, u0, n, dep, run);
  }
  LightMapLookup(LightMap(), run.px, run.py, n, run.light);
  std::fill(run.occ, run.occ + n, 1.0f);
  for (std::size_t p = 0; p < f.persons->size(); ++p) {
    const Point2 c = (*f.persons)[p];
    const float reach = static_cast<float>(world.people[p].radius_m) + 6.0f / f.dark_inv;
    if (near_box(static_cast<float>(c.x), static_cast<float>(c.y), reach + 0.01f))
      DarkenAroundPerson(f, p, n, run);
  }
  std::fill(run.spec, run.spec + n, 0.0f);
  for (std::size_t li = 0; li < f.spec.size(); ++li) {
    const HighlightBox& b = f.boxes[li];
    int ia = 0, ib = 0;
    if (affine_rays) {
      BoxRange(b, {run.px[0], run.py[0]}, {run.px[n - 1], run.py[n - 1]}, n, &ia, &ib);
      const auto [c0, c1] = f.cone[v * f.spec.size() + li];
      ia = std::max(ia, c0 - u0);
      ib = std::min(ib, c1 - u0);
    } else if (x1 >= b.lo.x && x0 <= b.hi.x && y1 >= b.lo.y && y0 <= b.hi.y) {
      ib = n;  // lens distortion: rows are curves, the whole chunk
    }
    if (ia < ib)
      AddHighlight(f.spec[li], run.px + ia, run.py + ia, ib - ia, f.cx, f.cy, f.cz2, run.spec + ia);
  }
  FloorIndices(run, n, f.exposure_q);
  for (int i = 0; i < n; ++i) {
    rad[3 * i] = gamma_lut[run.i0[i]];
    rad[3 * i + 1] = gamma_lut[run.i1[i]];
    rad[3 * i + 2] = gamma_lut[run.i2[i]];
  }
}

// Blends a floor square into the chunk's colours, anti-aliased over the pixel's footprint.
void Renderer::Impl::AddSquare(const FloorFrame& f, const FloorSquareF& sq, int v, int u0, int n,
                               const float* dep, ShadeBatch& run) const {
  for (int i = 0; i < n; ++i) {
    const float qx = run.px[i] - sq.x;
    const float qy = run.py[i] - sq.y;
    const float half = sq.half;
    if (std::abs(qx) > half * 1.5f + 0.05f || std::abs(qy) > half * 1.5f + 0.05f) continue;
    const float lx = sq.ca * qx + sq.sa * qy, ly = -sq.sa * qx + sq.ca * qy;
    const float inside = half - std::max(std::abs(lx), std::abs(ly));
    const PixelRay d = WorldRay(u0 + i, v, f.rc, f.rs);
    const float norm = std::sqrt(d.dx * d.dx + d.dy * d.dy + d.dz * d.dz);
    const float foot = dep[i] * norm * norm / (fx * std::max(1e-3f, -d.dz));
    const float cover = std::clamp(0.5f + inside / std::max(1e-5f, foot), 0.0f, 1.0f);
    if (cover <= 0) continue;
    run.c0[i] = run.c0[i] + cover * (sq.bgr[0] - run.c0[i]);
    run.c1[i] = run.c1[i] + cover * (sq.bgr[1] - run.c1[i]);
    run.c2[i] = run.c2[i] + cover * (sq.bgr[2] - run.c2[i]);
  }
}

// The soft darkening of the floor around a person's feet (people are not in the light map).
void Renderer::Impl::DarkenAroundPerson(const FloorFrame& f, std::size_t p, int n,
                                        ShadeBatch& run) const {
  const float ox = static_cast<float>((*f.persons)[p].x);
  const float oy = static_cast<float>((*f.persons)[p].y);
  const float rr = static_cast<float>(world.people[p].radius_m);
  const float reach = rr + 6.0f / f.dark_inv;
  for (int i = 0; i < n; ++i) {
    const float ex = run.px[i] - ox;
    const float ey = run.py[i] - oy;
    if (ex * ex + ey * ey > reach * reach) continue;
    const float d = std::max(0.0f, std::sqrt(ex * ex + ey * ey) - rr);
    run.occ[i] = std::min(run.occ[i], 1.0f - f.darkening * std::exp(-d * f.dark_inv));
  }
}

}  // namespace floornav::sim
