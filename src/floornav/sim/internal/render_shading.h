// Shading passes of the fast renderer over arrays of pixels (a chunk of a floor run, or the
// obstacle pixels of a tile), written for the vectoriser; plus the sensor noise pass. Every
// pass does the per-pixel arithmetic of the reference renderer in the same order, so the
// result does not depend on the chunk length or the instruction set (the x86-64 build adds
// AVX2 clones without FMA, which compute the same bits).
#pragma once

#include <cstdint>

#include "floornav/core/geometry.h"
#include "floornav/sim/internal/render_intersect.h"

namespace floornav::sim::internal {

inline constexpr int kRun = 256;  // longest chunk of a run shaded at once

// Pixels shaded together, as a structure of arrays: a chunk of a floor run, or the obstacle
// pixels of a tile.
struct ShadeBatch {
  alignas(32) float px[kRun], py[kRun], pz[kRun];  // the hit point
  alignas(32) float nx[kRun], ny[kRun], nz[kRun];  // its normal (obstacles)
  alignas(32) float c0[kRun], c1[kRun], c2[kRun];  // texture colour, linear B, G, R
  alignas(32) float light[kRun], occ[kRun], spec[kRun];
  alignas(32) std::int32_t i0[kRun], i1[kRun], i2[kRun];  // gamma table indices
  // Obstacle pixels with the plain texture (most walls), textured in one pass: their index in
  // the batch, surface coordinates and contrast.
  alignas(32) float plain_s[kRun], plain_t[kRun], plain_k[kRun], plain_tex[kRun];
  std::int32_t plain_idx[kRun];
  int n_plain = 0;
  std::uint8_t* out[kRun];  // where each obstacle pixel's BGR goes
};

// The light map's bilinear lookup constants (see Renderer::Impl::LightMap).
struct LightMapView {
  const float* data;
  int stride, row1, col1;  // row1 / col1: offsets of the next row / column (0 if only one)
  float inv_res, off_x, off_y, max_x, max_y;
  int last_ix, last_iy;
};

// A light's highlight constants (floor pixels, camera height cz).
struct SpecLight {
  float x, y, cz_z, z2, gain, inv_falloff2;  // gain = gloss * intensity
};

// Where a light's highlight can fall on the floor (see RenderFast): the rectangle
// |e1 . (P - S)| <= major, |e2 . (P - S)| <= w, and its bounding box.
struct HighlightBox {
  Point2 s, e1, e2;
  double major = 0, w = 0;
  Point2 lo, hi;
};

// fxy = interleaved (x, y) pairs -> px, py.
void SplitXY(const float* __restrict fxy, int n, float* __restrict px, float* __restrict py);
// Speckle texture (Texture's kSpeckle with the constants hoisted) times the base colour.
void SpeckleColour(const float* __restrict px, const float* __restrict py, int n, float inv_grain,
                   float k2, float b0, float b1, float b2, float* __restrict c0,
                   float* __restrict c1, float* __restrict c2);
// A tile row that is all floor at depth t: labels, depths and floor points (rays a + u b).
void FloorSpan(int u0, int u1, float t, float cx, float cy, float ax, float ay, float bx, float by,
               std::uint8_t* __restrict lab, float* __restrict dep, float* __restrict fxy);
// Bilinear light map lookup, clamped at the border.
void LightMapLookup(const LightMapView& m, const float* __restrict px, const float* __restrict py,
                    int n, float* __restrict light);
// Adds one light's Phong highlight (cos^32 of the reflected ray and the light, 0 below 0.9).
void AddHighlight(const SpecLight& L, const float* __restrict px, const float* __restrict py, int n,
                  float cx, float cy, float cz2, float* __restrict spec);
// Exposure, gamma table indices: idx = colour * light * occlusion + highlight * occlusion.
void FloorIndices(ShadeBatch& r, int n, float exposure_q);
// ValueNoise(2 s, 2 t, 7) per pixel (the plain texture's noise), the same arithmetic.
void PlainNoise(const float* __restrict s, const float* __restrict t, int n, float* __restrict out);
// Gamma table indices of lit obstacle pixels: colour * light * occlusion.
void ObstacleIndices(ShadeBatch& r, int n, float exposure_q);
// Adds a point light's diffuse term to the first n obstacle pixels of b.
void AddDiffuse(const LightF& L, const ShadeBatch& b, int n, float* light);
// Sensor noise of one image row of n samples: per 4 samples one step of a 64-bit LCG seeded
// with `state`, whose 16-bit quarters pick `table` values (65536 + 1 padding entry); p + noise
// is clamped to 0..255 by `clamp`. `draws`: scratch of n + 8 entries.
void AddRowNoise(std::uint8_t* p, int n, std::uint64_t state, const std::int16_t* table,
                 const std::uint8_t* clamp, std::uint16_t* draws);
// The end of the run of floor labels that starts at u, at most `end`.
int FloorRunEnd(const std::uint8_t* lab, int u, int end);
// The index range [*ia, *ib) of the n floor points of a pinhole row from p0 to p1 that can be
// inside the box.
void BoxRange(const HighlightBox& b, Point2 p0, Point2 p1, int n, int* ia, int* ib);

}  // namespace floornav::sim::internal
