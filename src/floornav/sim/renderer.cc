#include "floornav/sim/renderer.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#if defined(__x86_64__)
#include <immintrin.h>
#endif
#include <limits>
#include <mutex>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "floornav/core/check.h"
#include "floornav/sim/internal/scene.h"

namespace floornav::sim {
namespace {

using internal::Circle;
using internal::Prism;
using internal::Shade;

constexpr int kTile = 16;
constexpr float DegToRadF(float d) { return d * 3.14159265f / 180.0f; }
constexpr float kInf = std::numeric_limits<float>::infinity();

inline std::uint64_t SplitMix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

inline std::uint32_t Hash2(std::int32_t x, std::int32_t y, std::uint32_t salt) {
  std::uint32_t h = static_cast<std::uint32_t>(x) * 0x8da6b343u ^
                    static_cast<std::uint32_t>(y) * 0xd8163841u ^ salt * 0xcb1ab31fu;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return h;
}
// floor(x) as an integer, for |x| < 2^31 (std::floor without SSE4.1 is a library call).
inline std::int32_t FloorInt(float x) {
  const std::int32_t i = static_cast<std::int32_t>(x);
  return i - (x < static_cast<float>(i) ? 1 : 0);
}
inline float Hash01(std::int32_t x, std::int32_t y, std::uint32_t salt) {
  return static_cast<float>(Hash2(x, y, salt) >> 8) * (1.0f / 16777216.0f);
}
inline float ValueNoise(float x, float y, std::uint32_t salt) {
  const std::int32_t ix = FloorInt(x), iy = FloorInt(y);
  const float fx = static_cast<float>(ix), fy = static_cast<float>(iy);
  float tx = x - fx, ty = y - fy;
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  const float a = Hash01(ix, iy, salt), b = Hash01(ix + 1, iy, salt);
  const float c = Hash01(ix, iy + 1, salt), d = Hash01(ix + 1, iy + 1, salt);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}

// Texture at surface coordinates (s, t) in metres: a brightness factor and a grout flag.
inline float Texture(const Shade& sh, float s, float t, bool* grout) {
  *grout = false;
  const float k = sh.contrast;
  switch (sh.texture) {
    case internal::kPlain:
      return 1.0f + k * (ValueNoise(s * 2.0f, t * 2.0f, 7) - 0.5f);
    case internal::kSpeckle: {
      const float g = sh.scale_m / 30.0f;
      const float v = Hash01(FloorInt(s / g), FloorInt(t / g), 11);
      return 1.0f + 2.0f * k * (v - 0.5f);
    }
    case internal::kCarpet: {
      const float g = sh.scale_m / 30.0f;
      const float v = Hash01(FloorInt(s / g), FloorInt(t / g), 13);
      const float blot = ValueNoise(s / sh.scale_m, t / sh.scale_m, 17);
      return 1.0f + 1.4f * k * (v - 0.5f) + 1.2f * k * (blot - 0.5f);
    }
    case internal::kTiles: {
      const float a = s / sh.scale_m, b = t / sh.scale_m;
      const float fa = static_cast<float>(FloorInt(a)), fb = static_cast<float>(FloorInt(b));
      const float ga = (a - fa) * sh.scale_m, gb = (b - fb) * sh.scale_m;
      const float w = sh.grout_width_m * 0.5f;
      if (ga < w || ga > sh.scale_m - w || gb < w || gb > sh.scale_m - w) {
        *grout = true;
        return 1.0f;
      }
      const float tone = Hash01(static_cast<std::int32_t>(fa), static_cast<std::int32_t>(fb), 19);
      const float g = sh.scale_m / 40.0f;
      const float v = Hash01(FloorInt(s / g), FloorInt(t / g), 23);
      return 1.0f + k * (tone - 0.5f) + 0.6f * k * (v - 0.5f);
    }
    case internal::kPlanks: {
      const float row = static_cast<float>(FloorInt(t / sh.scale_m));
      const std::int32_t irow = static_cast<std::int32_t>(row);
      const float len = 6.0f * sh.scale_m;
      const float shift = Hash01(irow, 0, 29) * len;
      const float col = static_cast<float>(FloorInt((s + shift) / len));
      const std::int32_t icol = static_cast<std::int32_t>(col);
      const float tone = Hash01(icol, irow, 31);
      const float within_t = t - row * sh.scale_m;
      const float within_s = s + shift - col * len;
      if (within_t < 0.002f || within_s < 0.003f) {
        *grout = true;
        return 1.0f;
      }
      const float grain =
          std::sin(within_t * 180.0f + 8.0f * ValueNoise(s * 1.5f, t * 6.0f, 37) + tone * 6.0f);
      return 1.0f + k * (tone - 0.5f) * 1.6f + 0.5f * k * grain;
    }
    default:
      return 1.0f;
  }
}

struct PixelRay {
  float dx, dy, dz;  // base-frame direction, t along it = optical depth
};

struct TileInfo {
  double bearing = 0;               // base frame, rad
  double half_width = 0;            // rad
  double range = 0;                 // horizontal distance bound from the camera, m
  float cdx = 0, cdy = 0, cdz = 1;  // unit centre ray, base frame
  float cos_radius = 1;             // cos of the largest angle between a ray and the centre ray
  float max_hor = 1;                // largest horizontal length of a ray (per unit depth)
};

struct LightF {
  float x, y, z, intensity, inv_falloff2;
};

// A prism with a quadrilateral footprint in floats, for the per-pixel loop.
struct PrismF {
  float nx[4], ny[4], off[4];
  float zmin, zmax;
};

struct Hit {
  float t = kInf;
  int kind = 0;  // 0 none, 1 floor, 2 prism, 3 circle, 4 person
  int id = -1;
  float nx = 0, ny = 0, nz = 0;
};

// Candidates of a tile for the fast path: camera-relative constants, so that a pixel does the
// same float arithmetic as IntersectPrism / IntersectCircle with fewer operations.
struct CandPrism {
  float lb;                    // no ray of the tile reaches the prism at a depth below this
  float z0, z1;                // zmin - cz, zmax - cz
  float nx[4], ny[4], num[4];  // num = offset - n . camera
  int id;
};
struct CandCircle {
  float lb;
  float ox, oy, o2, r2, cc, z0, z1;  // camera - centre, |o|^2, r^2, |o|^2 - r^2, z - cz
  int kind, id;                      // kind 3 static circle, 4 person
};
struct FloorSquareF {
  float x, y, half, ca, sa;
  std::array<float, 3> bgr;
  double reach;  // radius around (x, y) outside which the square cannot colour a pixel
};

inline CandCircle MakeCandCircle(float ccx, float ccy, float r, float zmin, float zmax, int kind,
                                 int id, float cx, float cy, float cz, float lb_scale) {
  CandCircle c;
  c.ox = cx - ccx;
  c.oy = cy - ccy;
  c.o2 = c.ox * c.ox + c.oy * c.oy;
  c.r2 = r * r;
  c.cc = c.o2 - c.r2;
  c.z0 = zmin - cz;
  c.z1 = zmax - cz;
  c.kind = kind;
  c.id = id;
  c.lb = std::max(0.0f, std::sqrt(c.o2) - r) * lb_scale;
  return c;
}

// IntersectPrism with the camera-relative constants of a candidate.
inline void IntersectCandPrism(const CandPrism& p, float dx, float dy, float dz, float inv_dz,
                               Hit* hit) {
  float t_enter = 1e-4f, t_exit = hit->t;
  int face = -3;  // -1 top, -2 bottom, >= 0 edge; -3 = started inside
  if (dz != 0.0f) {
    float t0 = p.z0 * inv_dz;
    float t1 = p.z1 * inv_dz;
    int f0 = -2, f1 = -1;
    if (t0 > t1) {
      std::swap(t0, t1);
      std::swap(f0, f1);
    }
    if (t0 > t_enter) {
      t_enter = t0;
      face = f0;
    }
    t_exit = std::min(t_exit, t1);
  } else if (p.z0 > 0 || p.z1 < 0) {
    return;
  }
  if (t_enter > t_exit) return;
  for (int i = 0; i < 4; ++i) {
    const float denom = p.nx[i] * dx + p.ny[i] * dy;
    const float num = p.num[i];
    if (denom == 0.0f) {
      if (num < 0) return;
      continue;
    }
    const float t = num / denom;
    if (denom < 0) {
      if (t > t_enter) {
        t_enter = t;
        face = i;
      }
    } else {
      t_exit = std::min(t_exit, t);
    }
    if (t_enter > t_exit) return;
  }
  if (face == -3) return;  // the camera is inside the prism
  hit->t = t_enter;
  hit->kind = 2;
  hit->id = p.id;
  if (face >= 0) {
    hit->nx = p.nx[face];
    hit->ny = p.ny[face];
    hit->nz = 0;
  } else {
    hit->nx = hit->ny = 0;
    hit->nz = face == -1 ? 1.0f : -1.0f;
  }
}

// IntersectCircle with the camera-relative constants of a candidate; a = dx^2 + dy^2.
inline void IntersectCandCircle(const CandCircle& c, float dx, float dy, float dz, float a,
                                Hit* hit) {
  float t_enter = 1e-4f, t_exit = hit->t;
  int face = -3;
  if (a < 1e-18f) {
    if (c.o2 > c.r2) return;
  } else {
    const float b = c.ox * dx + c.oy * dy;
    const float disc = b * b - a * c.cc;
    if (disc < 0) return;
    const float sq = std::sqrt(disc);
    const float t0 = (-b - sq) / a, t1 = (-b + sq) / a;
    if (t0 > t_enter) {
      t_enter = t0;
      face = 0;
    }
    t_exit = std::min(t_exit, t1);
    if (t_enter > t_exit) return;
  }
  if (std::abs(dz) > 1e-12f) {
    float t0 = c.z0 / dz, t1 = c.z1 / dz;
    int f0 = -2, f1 = -1;
    if (t0 > t1) {
      std::swap(t0, t1);
      std::swap(f0, f1);
    }
    if (t0 > t_enter) {
      t_enter = t0;
      face = f0;
    }
    t_exit = std::min(t_exit, t1);
  } else if (c.z0 > 0 || c.z1 < 0) {
    return;
  }
  if (t_enter > t_exit || face == -3) return;
  hit->t = t_enter;
  hit->kind = c.kind;
  hit->id = c.id;
  if (face == 0) {
    const float px = c.ox + t_enter * dx, py = c.oy + t_enter * dy;
    const float inv = 1.0f / std::max(1e-6f, std::sqrt(px * px + py * py));
    hit->nx = px * inv;
    hit->ny = py * inv;
    hit->nz = 0;
  } else {
    hit->nx = hit->ny = 0;
    hit->nz = face == -1 ? 1.0f : -1.0f;
  }
}

// ---- Floor shading in passes over a run of floor pixels ----
// The floor is most of a frame. Its pixels are shaded per run of consecutive floor pixels of a
// row, one pass per term over arrays (texture, light map, each light's highlight, packing), so
// that the compiler vectorises each pass; every pass does the per-pixel arithmetic of the
// reference in the same order, so the result does not depend on the run length or the
// instruction set.

// Hot loops get an AVX2 clone next to the baseline x86-64 code, picked at load time (GCC
// function multiversioning). AVX2 without FMA: the clones compute the same bits as the
// baseline. Off under the sanitizers (ifunc resolvers run before their runtime).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && \
    !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define FLOORNAV_SIM_SIMD __attribute__((target_clones("avx2", "default")))
#define FLOORNAV_SIM_X86_AVX2 1
#else
#define FLOORNAV_SIM_SIMD
#define FLOORNAV_SIM_X86_AVX2 0
#endif

constexpr int kRun = 256;  // longest chunk of a run shaded at once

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

// The light map's bilinear lookup constants (see FastFloorLightAt).
struct LightMapView {
  const float* data;
  int stride, row1, col1;  // row1 / col1: offsets of the next row / column (0 if only one)
  float inv_res, off_x, off_y, max_x, max_y;
  int last_ix, last_iy;
};

FLOORNAV_SIM_SIMD void SplitXY(const float* __restrict fxy, int n, float* __restrict px,
                               float* __restrict py) {
  for (int i = 0; i < n; ++i) {
    px[i] = fxy[2 * i];
    py[i] = fxy[2 * i + 1];
  }
}

// Speckle texture (Texture's kSpeckle with the constants hoisted) times the base colour.
FLOORNAV_SIM_SIMD void SpeckleColour(const float* __restrict px, const float* __restrict py, int n,
                                     float inv_grain, float k2, float b0, float b1, float b2,
                                     float* __restrict c0, float* __restrict c1,
                                     float* __restrict c2) {
  for (int i = 0; i < n; ++i) {
    const std::uint32_t h = Hash2(FloorInt(px[i] * inv_grain), FloorInt(py[i] * inv_grain), 11);
    // h >> 8 < 2^24: the signed conversion is exact and vectorises.
    const float tv = static_cast<float>(static_cast<std::int32_t>(h >> 8)) * (1.0f / 16777216.0f);
    const float tex = 1.0f + k2 * (tv - 0.5f);
    c0[i] = b0 * tex;
    c1[i] = b1 * tex;
    c2[i] = b2 * tex;
  }
}

// A tile row that is all floor at depth t: labels, depths and floor points (rays a + u b).
FLOORNAV_SIM_SIMD void FloorSpan(int u0, int u1, float t, float cx, float cy, float ax, float ay,
                                 float bx, float by, std::uint8_t* __restrict lab,
                                 float* __restrict dep, float* __restrict fxy) {
  for (int u = u0; u < u1; ++u) {
    const float fu = static_cast<float>(u);
    const float dx = ax + fu * bx, dy = ay + fu * by;
    lab[u] = kLabelFloor;
    dep[u] = t;
    fxy[2 * u] = cx + t * dx;
    fxy[2 * u + 1] = cy + t * dy;
  }
}

// Bilinear light map lookup, clamped at the border (FastFloorLightAt per pixel).
FLOORNAV_SIM_SIMD void LightMapLookup(const LightMapView& m, const float* __restrict px,
                                      const float* __restrict py, int n, float* __restrict light) {
  const float* __restrict data = m.data;
  const float inv_res = m.inv_res, off_x = m.off_x, off_y = m.off_y;
  const float max_x = m.max_x, max_y = m.max_y;
  const int stride = m.stride, row1 = m.row1, col1 = m.col1;
  const int last_ix = m.last_ix, last_iy = m.last_iy;
  for (int i = 0; i < n; ++i) {
    const float fxv = px[i] * inv_res + off_x;
    const float fyv = py[i] * inv_res + off_y;
    const float cxv = std::min(std::max(fxv, 0.0f), max_x);
    const float cyv = std::min(std::max(fyv, 0.0f), max_y);
    const int ix = std::min(static_cast<int>(cxv), last_ix);
    const int iy = std::min(static_cast<int>(cyv), last_iy);
    const float tx = cxv - static_cast<float>(ix), ty = cyv - static_cast<float>(iy);
    const int k = iy * stride + ix;
    const float v00 = data[k], v01 = data[k + col1];
    const float v10 = data[k + row1], v11 = data[k + row1 + col1];
    const float a = v00 + (v01 - v00) * tx;
    const float b = v10 + (v11 - v10) * tx;
    light[i] = a + (b - a) * ty;
  }
}

// A light's highlight constants (floor pixels, camera height cz).
struct SpecLight {
  float x, y, cz_z, z2, gain, inv_falloff2;  // gain = gloss * intensity
};

inline std::int32_t Bits(float x) { return std::bit_cast<std::int32_t>(x); }

// Adds one light's Phong highlight. Without roots: P - C' (C' the camera mirrored by the floor)
// runs along the reflected ray, so with l = L - P, cos^2 = ((P - C') . l)^2 / (|P - C'|^2 |l|^2);
// a highlight needs cos >= 0.9. Computed for every pixel and kept by a mask; the tests compare
// bit patterns (ordered like the values for non-negative floats) because float comparisons
// keep GCC from vectorising under -ftrapping-math.
FLOORNAV_SIM_SIMD void AddHighlight(const SpecLight& L, const float* __restrict px,
                                    const float* __restrict py, int n, float cx, float cy,
                                    float cz2, float* __restrict spec) {
  const float lx0 = L.x, ly0 = L.y, cz_z = L.cz_z, z2 = L.z2;
  const float gain = L.gain, inv_falloff2 = L.inv_falloff2;
  for (int i = 0; i < n; ++i) {
    const float hx = px[i] - cx, hy = py[i] - cy;
    const float q = hx * hx + hy * hy + cz2;
    const float lx = lx0 - px[i], ly = ly0 - py[i];
    const float dot = hx * lx + hy * ly + cz_z;
    const float d2 = lx * lx + ly * ly + z2;
    const float qd2 = q * d2;  // > 0
    const float dot2 = dot * dot;
    float pw = dot2 / qd2;  // cos^2 -> cos^32
    pw *= pw;
    pw *= pw;
    pw *= pw;
    pw *= pw;
    const float add = gain / (1.0f + d2 * inv_falloff2) * pw;
    // dot > 0 and dot2 >= 0.81 qd2.
    const std::int32_t keep = (Bits(dot) > 0) & (Bits(dot2) >= Bits(0.81f * qd2)) ? -1 : 0;
    spec[i] += std::bit_cast<float>(Bits(add) & keep);
  }
}

// Exposure, gamma table indices: idx = colour * light * occlusion + highlight * occlusion.
FLOORNAV_SIM_SIMD void FloorIndices(ShadeBatch& r, int n, float exposure_q) {
  for (int i = 0; i < n; ++i) {
    const float gain = r.light[i] * r.occ[i] * exposure_q;
    const float specular = r.spec[i] * r.occ[i] * exposure_q;
    r.i0[i] = std::clamp(static_cast<int>(r.c0[i] * gain + specular), 0, 4095);
    r.i1[i] = std::clamp(static_cast<int>(r.c1[i] * gain + specular), 0, 4095);
    r.i2[i] = std::clamp(static_cast<int>(r.c2[i] * gain + specular), 0, 4095);
  }
}

// ValueNoise(2 s, 2 t, 7) per pixel (the plain texture's noise), the same arithmetic.
FLOORNAV_SIM_SIMD void PlainNoise(const float* __restrict s, const float* __restrict t, int n,
                                  float* __restrict out) {
  for (int i = 0; i < n; ++i) {
    const float x = s[i] * 2.0f, y = t[i] * 2.0f;
    const std::int32_t ix = FloorInt(x), iy = FloorInt(y);
    float tx = x - static_cast<float>(ix), ty = y - static_cast<float>(iy);
    tx = tx * tx * (3 - 2 * tx);
    ty = ty * ty * (3 - 2 * ty);
    auto h01 = [](std::int32_t hx, std::int32_t hy) {
      const std::uint32_t h = Hash2(hx, hy, 7);
      return static_cast<float>(static_cast<std::int32_t>(h >> 8)) * (1.0f / 16777216.0f);
    };
    const float a = h01(ix, iy), b = h01(ix + 1, iy);
    const float c = h01(ix, iy + 1), d = h01(ix + 1, iy + 1);
    out[i] = (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
  }
}

// Gamma table indices of lit obstacle pixels: colour * light * occlusion.
FLOORNAV_SIM_SIMD void ObstacleIndices(ShadeBatch& r, int n, float exposure_q) {
  for (int i = 0; i < n; ++i) {
    const float gain = r.light[i] * r.occ[i] * exposure_q;
    r.i0[i] = std::clamp(static_cast<int>(r.c0[i] * gain), 0, 4095);
    r.i1[i] = std::clamp(static_cast<int>(r.c1[i] * gain), 0, 4095);
    r.i2[i] = std::clamp(static_cast<int>(r.c2[i] * gain), 0, 4095);
  }
}

// Adds a point light's diffuse term to obstacle pixels [i0, n): intensity * cos(incidence) /
// (1 + d^2 / falloff^2) / d, one division instead of two (equal to a few ulps).
void AddDiffuseScalar(const LightF& L, const ShadeBatch& b, int i0, int n, float* light) {
  for (int i = i0; i < n; ++i) {
    const float lx = L.x - b.px[i], ly = L.y - b.py[i], lz = L.z - b.pz[i];
    const float cosi_d = lx * b.nx[i] + ly * b.ny[i] + lz * b.nz[i];
    if (cosi_d <= 0) continue;
    const float d2 = lx * lx + ly * ly + lz * lz;
    light[i] += L.intensity * cosi_d / ((1.0f + d2 * L.inv_falloff2) * std::sqrt(d2));
  }
}

#if FLOORNAV_SIM_X86_AVX2
// AddDiffuseScalar eight pixels at a time, written with intrinsics because std::sqrt (errno)
// keeps the vectoriser away; the same operations in the same order, so the same bits.
__attribute__((target("avx2"))) void AddDiffuseAvx2(const LightF& L, const ShadeBatch& b, int n,
                                                    float* light) {
  const __m256 x = _mm256_set1_ps(L.x), y = _mm256_set1_ps(L.y), z = _mm256_set1_ps(L.z);
  const __m256 in = _mm256_set1_ps(L.intensity), inv = _mm256_set1_ps(L.inv_falloff2);
  const __m256 one = _mm256_set1_ps(1.0f), zero = _mm256_setzero_ps();
  int i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m256 lx = _mm256_sub_ps(x, _mm256_load_ps(b.px + i));
    const __m256 ly = _mm256_sub_ps(y, _mm256_load_ps(b.py + i));
    const __m256 lz = _mm256_sub_ps(z, _mm256_load_ps(b.pz + i));
    const __m256 cosi_d = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(lx, _mm256_load_ps(b.nx + i)),
                                                      _mm256_mul_ps(ly, _mm256_load_ps(b.ny + i))),
                                        _mm256_mul_ps(lz, _mm256_load_ps(b.nz + i)));
    const __m256 d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(lx, lx), _mm256_mul_ps(ly, ly)),
                                    _mm256_mul_ps(lz, lz));
    const __m256 den =
        _mm256_mul_ps(_mm256_add_ps(one, _mm256_mul_ps(d2, inv)), _mm256_sqrt_ps(d2));
    const __m256 add = _mm256_div_ps(_mm256_mul_ps(in, cosi_d), den);
    const __m256 lit = _mm256_cmp_ps(cosi_d, zero, _CMP_GT_OQ);
    _mm256_storeu_ps(light + i, _mm256_add_ps(_mm256_loadu_ps(light + i), _mm256_and_ps(add, lit)));
  }
  AddDiffuseScalar(L, b, i, n, light);
}
#endif

void AddDiffuse(const LightF& L, const ShadeBatch& b, int n, float* light) {
#if FLOORNAV_SIM_X86_AVX2
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) return AddDiffuseAvx2(L, b, n, light);
#endif
  AddDiffuseScalar(L, b, 0, n, light);
}

// Sensor noise of one image row of n samples (see Finish): per 4 samples one step of a 64-bit
// LCG, whose 16-bit quarters pick table values; p + noise is clamped to 0..255 by `clamp`.
void AddRowNoiseScalar(std::uint8_t* p, int n, std::uint64_t state, const std::int16_t* table,
                       const std::uint8_t* clamp) {
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    const std::uint64_t z = state ^ (state >> 29);
    p[i] = clamp[p[i] + table[z & 0xffff]];
    p[i + 1] = clamp[p[i + 1] + table[(z >> 16) & 0xffff]];
    p[i + 2] = clamp[p[i + 2] + table[(z >> 32) & 0xffff]];
    p[i + 3] = clamp[p[i + 3] + table[z >> 48]];
  }
  state = state * 6364136223846793005ULL + 1442695040888963407ULL;
  std::uint64_t z = state ^ (state >> 29);
  for (; i < n; ++i, z >>= 16) p[i] = clamp[p[i] + table[z & 0xffff]];
}

#if FLOORNAV_SIM_X86_AVX2
// AddRowNoiseScalar with the draws of the row made first (the serial recurrence, into
// `draws`, n + 8 entries) and then applied 8 samples at a time: a gather of the table values
// (32-bit reads, the table is padded by one entry), saturating packs for the clamp.
__attribute__((target("avx2"))) void AddRowNoiseAvx2(std::uint8_t* p, int n, std::uint64_t state,
                                                     const std::int16_t* table,
                                                     const std::uint8_t* clamp,
                                                     std::uint16_t* draws) {
  const int body = n / 4 * 4;
  for (int i = 0; i < body; i += 4) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    const std::uint64_t z = state ^ (state >> 29);
    std::memcpy(draws + i, &z, 8);  // little-endian: draws[i + k] = z >> 16 k
  }
  int i = 0;
  for (; i + 8 <= body; i += 8) {
    const __m256i idx =
        _mm256_cvtepu16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(draws + i)));
    __m256i noise = _mm256_i32gather_epi32(reinterpret_cast<const int*>(table), idx, 2);
    noise = _mm256_srai_epi32(_mm256_slli_epi32(noise, 16), 16);  // the low 16 bits, signed
    const __m256i pix =
        _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p + i)));
    const __m256i sum = _mm256_add_epi32(pix, noise);
    const __m128i w =
        _mm_packs_epi32(_mm256_castsi256_si128(sum), _mm256_extracti128_si256(sum, 1));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(p + i), _mm_packus_epi16(w, w));
  }
  for (; i < body; ++i) p[i] = clamp[p[i] + table[draws[i]]];
  state = state * 6364136223846793005ULL + 1442695040888963407ULL;
  std::uint64_t z = state ^ (state >> 29);
  for (; i < n; ++i, z >>= 16) p[i] = clamp[p[i] + table[z & 0xffff]];
}
#endif

void AddRowNoise(std::uint8_t* p, int n, std::uint64_t state, const std::int16_t* table,
                 const std::uint8_t* clamp, [[maybe_unused]] std::uint16_t* draws) {
#if FLOORNAV_SIM_X86_AVX2
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) return AddRowNoiseAvx2(p, n, state, table, clamp, draws);
#endif
  AddRowNoiseScalar(p, n, state, table, clamp);
}

// The end of the run of floor labels that starts at u, at most `end`: 8 labels at a time.
int FloorRunEnd(const std::uint8_t* lab, int u, int end) {
  int e = u + 1;
  for (std::uint64_t w; e + 8 <= end; e += 8) {
    std::memcpy(&w, lab + e, 8);
    if (w != 0x0101010101010101ULL * kLabelFloor) break;
  }
  while (e < end && lab[e] == kLabelFloor) ++e;
  return e;
}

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

// Where a light's highlight can fall on the floor (see RenderFast): the rectangle
// |e1 . (P - S)| <= major, |e2 . (P - S)| <= w, and its bounding box.
struct HighlightBox {
  Point2 s, e1, e2;
  double major = 0, w = 0;
  Point2 lo, hi;
};

// The index range [*ia, *ib) of the n floor points P_i = P_0 + i (P_{n-1} - P_0) / (n - 1)
// (a pinhole row: affine in the column) that can be inside the box, one point of margin each
// side (the box is padded by far more than the float rounding of the points).
void BoxRange(const HighlightBox& b, Point2 p0, Point2 p1, int n, int* ia, int* ib) {
  *ia = *ib = 0;
  const Point2 d = n > 1 ? (p1 - p0) / (n - 1) : Point2{0, 0};
  double lo = 0, hi = n - 1;
  const std::array<std::pair<Point2, double>, 4> planes = {
      {{b.e1, b.major}, {-b.e1, b.major}, {b.e2, b.w}, {-b.e2, b.w}}};
  for (const auto& [nrm, off] : planes) {
    const double g0 = Dot(nrm, p0 - b.s) - off;  // inside while g0 + i * gd <= 0
    const double gd = Dot(nrm, d);
    if (std::abs(gd) < 1e-12) {
      if (g0 > 0) return;
      continue;
    }
    if (gd > 0) {
      hi = std::min(hi, -g0 / gd);
    } else {
      lo = std::max(lo, -g0 / gd);
    }
    if (lo > hi + 2) return;
  }
  *ia = std::max(0, static_cast<int>(std::floor(lo)) - 1);
  *ib = std::min(n, static_cast<int>(std::ceil(hi)) + 2);
}

}  // namespace

Point2 PersonPositionAt(const Person& person, double time_s) {
  const auto& w = person.waypoints;
  if (w.empty()) return {};
  if (w.size() == 1) return w[0];
  double total = 0;
  for (std::size_t i = 0; i < w.size(); ++i) total += Distance(w[i], w[(i + 1) % w.size()]);
  if (total <= 0) return w[0];
  double s = std::fmod(person.start_offset_m + person.speed_mps * time_s, total);
  if (s < 0) s += total;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const Point2 a = w[i], b = w[(i + 1) % w.size()];
    const double len = Distance(a, b);
    if (s <= len || i + 1 == w.size()) {
      return len > 0 ? a + (std::min(s, len) / len) * (b - a) : a;
    }
    s -= len;
  }
  return w[0];
}

struct Renderer::Impl {
  World world;
  SimCameraOptions options;
  internal::Scene scene;
  internal::GridIndex index;
  std::vector<Shade> person_shades;
  int width = 0, height = 0;
  std::vector<PixelRay> rays;
  // Without distortion: row_rays[v] is the ray of (0, v) and ray_du the change per pixel in u.
  bool affine_rays = false;
  std::vector<PixelRay> row_rays;
  PixelRay ray_du{0, 0, 0};
  int tiles_x = 0, tiles_y = 0;
  std::vector<TileInfo> tiles;
  Eigen::Vector3d cam_base;
  // Distance to the nearest floor-standing static obstacle, for the base darkening.
  cv::Mat dist_field;  // CV_32F, metres
  // Floor brightness without people: ambient + point lights (diffuse) times the darkening at
  // obstacle bases, on the same grid as dist_field (samples at cell centres).
  cv::Mat light_map;  // CV_32F
  std::vector<PrismF> fprisms;
  std::vector<LightF> flights;
  Point2 dist_origin;
  double dist_res = 0.05;
  std::array<std::uint8_t, 4096> gamma_lut{};
  float fx = 1;
  std::vector<FloorSquareF> fsquares;
  float darkening_f = 0, dark_inv_m = 1;  // base darkening: depth and 1 / its length scale
  // Image buffers of earlier frames, reused once the caller has dropped them: a fresh 7 MB of
  // output per frame costs more in page faults than the rendering of the floor.
  mutable std::mutex pool_mutex;
  mutable std::vector<cv::Mat> pool;
  // FastFloorLightAt's constants.
  float lm_inv_res = 1, lm_off_x = 0, lm_off_y = 0, lm_max_x = 0, lm_max_y = 0;
  int lm_last_ix = 0, lm_last_iy = 0;
  const float* lm_data = nullptr;
  std::ptrdiff_t lm_stride = 0;
  static constexpr int kClampOffset = 512;
  std::vector<std::int16_t> noise_table;  // rounded noise values, 65536
  std::vector<std::uint8_t> clamp_lut;    // clamp_lut[kClampOffset + x] = clamp(x, 0, 255)

  Impl(const World& w, const SimCameraOptions& o) : world(w), options(o) {
    FLOORNAV_CHECK_MSG(Validate(options).has_value(), "invalid SimCameraOptions");
    FillDefaultBounds(world);
    scene = internal::BuildScene(world);
    index = internal::GridIndex(scene, 0.5);
    for (const auto& p : world.people) person_shades.push_back(internal::MakeShade(p.material));
    width = options.intrinsics.width_px;
    height = options.intrinsics.height_px;
    fx = static_cast<float>(options.intrinsics.fx_px);
    cam_base = CameraCenterInBase(options.mount);
    BuildRays();
    BuildTiles();
    BuildDistanceField();
    BuildLightMap();
    for (const auto& L : world.lighting.lights) {
      flights.push_back({static_cast<float>(L.position.x), static_cast<float>(L.position.y),
                         static_cast<float>(L.height_m), static_cast<float>(L.intensity),
                         static_cast<float>(1.0 / (L.falloff_m * L.falloff_m))});
    }
    for (const auto& p : scene.prisms) {
      FLOORNAV_CHECK(p.poly.size() == 4);
      PrismF f{};
      for (int i = 0; i < 4; ++i) {
        f.nx[i] = static_cast<float>(p.normals[i].x);
        f.ny[i] = static_cast<float>(p.normals[i].y);
        f.off[i] = static_cast<float>(p.offsets[i]);
      }
      f.zmin = static_cast<float>(p.zmin);
      f.zmax = static_cast<float>(p.zmax);
      fprisms.push_back(f);
    }
    for (const auto& sq : world.floor_squares) {
      FloorSquareF f;
      f.x = static_cast<float>(sq.pose.x);
      f.y = static_cast<float>(sq.pose.y);
      f.half = static_cast<float>(sq.side_m / 2);
      f.ca = static_cast<float>(std::cos(sq.pose.yaw_rad));
      f.sa = static_cast<float>(std::sin(sq.pose.yaw_rad));
      f.bgr = {std::pow(sq.color_rgb[2] / 255.0f, 2.2f), std::pow(sq.color_rgb[1] / 255.0f, 2.2f),
               std::pow(sq.color_rgb[0] / 255.0f, 2.2f)};
      f.reach = (f.half * 1.5 + 0.05) * std::sqrt(2.0) + 0.01;
      fsquares.push_back(f);
    }
    BuildNoiseTable();
    darkening_f = static_cast<float>(world.lighting.base_darkening);
    dark_inv_m = 1.0f / static_cast<float>(world.lighting.base_darkening_m);
    for (int i = 0; i < 4096; ++i) {
      const double lin = (i + 0.5) / 4096.0 * 1.25;  // covers 0..1.25 linear
      gamma_lut[i] =
          static_cast<std::uint8_t>(std::clamp(255.0 * std::pow(lin, 1 / 2.2) + 0.5, 0.0, 255.0));
    }
  }

  void BuildRays() {
    rays.resize(static_cast<std::size_t>(width) * height);
    const auto& k = options.intrinsics;
    const Eigen::Matrix3d R = R_base_camera(options.mount);
    std::vector<cv::Point2f> distorted, undistorted;
    const bool lens = !options.distortion.empty();
    if (lens) {
      distorted.reserve(rays.size());
      for (int v = 0; v < height; ++v)
        for (int u = 0; u < width; ++u) distorted.emplace_back(u, v);
      cv::Mat K(3, 3, CV_64F);
      const Eigen::Matrix3d Ke = CameraMatrix(k);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) K.at<double>(r, c) = Ke(r, c);
      cv::Mat D(1, static_cast<int>(options.distortion.size()), CV_64F);
      for (std::size_t i = 0; i < options.distortion.size(); ++i)
        D.at<double>(0, static_cast<int>(i)) = options.distortion[i];
      cv::undistortPoints(
          distorted, undistorted, K, D, cv::noArray(), cv::noArray(),
          cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 1e-10));
    }
    affine_rays = !lens;
    row_rays.resize(height);
    {
      const Eigen::Vector3d du = R * Eigen::Vector3d(1.0 / k.fx_px, 0.0, 0.0);
      ray_du = {static_cast<float>(du.x()), static_cast<float>(du.y()), static_cast<float>(du.z())};
      for (int v = 0; v < height; ++v) {
        const double yn = (v - k.cy_px) / k.fy_px;
        const Eigen::Vector3d d = R * Eigen::Vector3d((-k.cx_px - k.skew * yn) / k.fx_px, yn, 1.0);
        row_rays[v] = {static_cast<float>(d.x()), static_cast<float>(d.y()),
                       static_cast<float>(d.z())};
      }
    }
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        double xn, yn;
        if (lens) {
          const auto& p = undistorted[static_cast<std::size_t>(v) * width + u];
          xn = p.x;
          yn = p.y;
        } else {
          yn = (v - k.cy_px) / k.fy_px;
          xn = (u - k.cx_px - k.skew * yn) / k.fx_px;
        }
        const Eigen::Vector3d d = R * Eigen::Vector3d(xn, yn, 1.0);
        rays[static_cast<std::size_t>(v) * width + u] = {
            static_cast<float>(d.x()), static_cast<float>(d.y()), static_cast<float>(d.z())};
      }
    }
  }

  void BuildTiles() {
    tiles_x = (width + kTile - 1) / kTile;
    tiles_y = (height + kTile - 1) / kTile;
    tiles.resize(static_cast<std::size_t>(tiles_x) * tiles_y);
    const double h = cam_base.z();
    for (int ty = 0; ty < tiles_y; ++ty) {
      for (int tx = 0; tx < tiles_x; ++tx) {
        TileInfo& info = tiles[static_cast<std::size_t>(ty) * tiles_x + tx];
        const int u0 = tx * kTile, v0 = ty * kTile;
        const int u1 = std::min(width, u0 + kTile), v1 = std::min(height, v0 + kTile);
        // Centre bearing, then the largest deviation from it.
        const PixelRay& c = rays[static_cast<std::size_t>((v0 + v1) / 2) * width + (u0 + u1) / 2];
        const double bc = std::atan2(c.dy, c.dx);
        double dev = 0, range = 0;
        bool up = false;
        for (int v = v0; v < v1; ++v) {
          for (int u = u0; u < u1; ++u) {
            const PixelRay& r = rays[static_cast<std::size_t>(v) * width + u];
            const double hor = std::hypot(r.dx, r.dy);
            if (hor < 1e-9) continue;  // looking straight down: covered by any range
            dev = std::max(dev, std::abs(AngleDifference(std::atan2(r.dy, r.dx), bc)));
            if (r.dz >= 0) {
              up = true;
            } else {
              range = std::max(range, h * hor / -r.dz);
            }
          }
        }
        {
          const float n = std::sqrt(c.dx * c.dx + c.dy * c.dy + c.dz * c.dz);
          info.cdx = c.dx / n;
          info.cdy = c.dy / n;
          info.cdz = c.dz / n;
          float worst = 1;
          for (int v = v0; v < v1; ++v) {
            for (int u = u0; u < u1; ++u) {
              const PixelRay& r = rays[static_cast<std::size_t>(v) * width + u];
              const float rn = std::sqrt(r.dx * r.dx + r.dy * r.dy + r.dz * r.dz);
              worst = std::min(worst, (r.dx * info.cdx + r.dy * info.cdy + r.dz * info.cdz) / rn);
            }
          }
          info.cos_radius = worst;
        }
        {
          float hor = 1e-6f;
          for (int v = v0; v < v1; ++v) {
            for (int u = u0; u < u1; ++u) {
              const PixelRay& r = rays[static_cast<std::size_t>(v) * width + u];
              hor = std::max(hor, std::sqrt(r.dx * r.dx + r.dy * r.dy));
            }
          }
          info.max_hor = hor * 1.0001f;
        }
        info.bearing = bc;
        info.half_width = dev + 1e-6;
        info.range = up ? options.max_range_m : std::min(options.max_range_m, range * 1.001 + 1e-3);
      }
    }
  }

  void BuildDistanceField() {
    const mapping::OccupancyGrid occ = RasterizeWorld(world, dist_res);
    const auto& g = occ.geometry();
    dist_origin = g.origin;
    cv::Mat free_mask(g.height, g.width, CV_8UC1);
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x)
        free_mask.at<std::uint8_t>(y, x) = occ.at(x, y) == mapping::CellState::kOccupied ? 0 : 255;
    cv::distanceTransform(free_mask, dist_field, cv::DIST_L2, 5);
    dist_field *= dist_res;
  }

  void BuildLightMap() {
    light_map.create(dist_field.rows, dist_field.cols, CV_32F);
    const float darkening = static_cast<float>(world.lighting.base_darkening);
    const float dark_inv = 1.0f / static_cast<float>(world.lighting.base_darkening_m);
    for (int y = 0; y < light_map.rows; ++y) {
      for (int x = 0; x < light_map.cols; ++x) {
        const double px = dist_origin.x + (x + 0.5) * dist_res;
        const double py = dist_origin.y + (y + 0.5) * dist_res;
        double light = world.lighting.ambient;
        for (const auto& L : world.lighting.lights) {
          const double lx = L.position.x - px, ly = L.position.y - py, lz = L.height_m;
          const double d2 = lx * lx + ly * ly + lz * lz;
          light += L.intensity / (1 + d2 / (L.falloff_m * L.falloff_m)) * lz / std::sqrt(d2);
        }
        const float occ = 1.0f - darkening * std::exp(-dist_field.at<float>(y, x) * dark_inv);
        light_map.at<float>(y, x) = static_cast<float>(light) * occ;
      }
    }
    lm_inv_res = static_cast<float>(1.0 / dist_res);
    lm_off_x = static_cast<float>(-dist_origin.x / dist_res - 0.5);
    lm_off_y = static_cast<float>(-dist_origin.y / dist_res - 0.5);
    lm_max_x = static_cast<float>(light_map.cols - 1) - 1e-3f;
    lm_max_y = static_cast<float>(light_map.rows - 1) - 1e-3f;
    lm_last_ix = std::max(0, light_map.cols - 2);
    lm_last_iy = std::max(0, light_map.rows - 2);
    lm_data = light_map.ptr<float>(0);
    lm_stride = static_cast<std::ptrdiff_t>(light_map.step1());
  }

  // Bilinear lookup of the light map (clamped at its border).
  float FloorLightAt(float x, float y) const {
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

  // A rows x cols image of `type`, reusing a pooled buffer nobody else holds.
  cv::Mat Acquire(int rows, int cols, int type) const {
    std::lock_guard<std::mutex> lock(pool_mutex);
    for (const cv::Mat& m : pool) {
      if (m.rows == rows && m.cols == cols && m.type() == type && m.u != nullptr &&
          m.u->refcount == 1)
        return m;
    }
    cv::Mat m(rows, cols, type);
    if (pool.size() < 12) pool.push_back(m);
    return m;
  }

  // FloorLightAt with the constants precomputed and no division (equal to a few ulps).
  float FastFloorLightAt(float x, float y) const {
    const float fxv = x * lm_inv_res + lm_off_x;
    const float fyv = y * lm_inv_res + lm_off_y;
    const float cxv = std::min(std::max(fxv, 0.0f), lm_max_x);
    const float cyv = std::min(std::max(fyv, 0.0f), lm_max_y);
    const int ix = std::min(static_cast<int>(cxv), lm_last_ix);
    const int iy = std::min(static_cast<int>(cyv), lm_last_iy);
    const float tx = cxv - static_cast<float>(ix), ty = cyv - static_cast<float>(iy);
    const float* r0 = lm_data + static_cast<std::ptrdiff_t>(iy) * lm_stride;
    const float* r1 = iy + 1 < light_map.rows ? r0 + lm_stride : r0;
    const int ix1 = std::min(ix + 1, light_map.cols - 1);
    const float a = r0[ix] + (r0[ix1] - r0[ix]) * tx;
    const float b = r1[ix] + (r1[ix1] - r1[ix]) * tx;
    return a + (b - a) * ty;
  }

  float StaticDistanceAt(float x, float y) const {
    const int ix = static_cast<int>(std::floor((x - dist_origin.x) / dist_res));
    const int iy = static_cast<int>(std::floor((y - dist_origin.y) / dist_res));
    if (ix < 0 || iy < 0 || ix >= dist_field.cols || iy >= dist_field.rows) return 10.0f;
    return dist_field.at<float>(iy, ix);
  }

  // Wedge polygon (world frame) covering what a tile can see.
  std::vector<Point2> TileRegion(const TileInfo& t, Point2 c, double yaw) const {
    const double R = t.range;
    std::vector<Point2> poly;
    if (t.half_width > DegToRad(75)) {
      return {c + Point2{-R, -R}, c + Point2{R, -R}, c + Point2{R, R}, c + Point2{-R, R}};
    }
    const double b = t.bearing + yaw, hw = t.half_width;
    auto dir = [](double a) { return Point2{std::cos(a), std::sin(a)}; };
    const double Rt = R / std::cos(hw / 2);
    poly = {c, c + R * dir(b - hw), c + Rt * dir(b - hw / 2), c + Rt * dir(b + hw / 2),
            c + R * dir(b + hw)};
    return poly;
  }

  // Nearest hit with a prism, updating `hit` when nearer.
  static void IntersectPrism(const PrismF& p, int id, float cx, float cy, float cz, float dx,
                             float dy, float dz, float inv_dz, Hit* hit) {
    float t_enter = 1e-4f, t_exit = hit->t;
    int face = -3;  // -1 top, -2 bottom, >= 0 edge; -3 = started inside
    if (dz != 0.0f) {
      float t0 = (p.zmin - cz) * inv_dz;
      float t1 = (p.zmax - cz) * inv_dz;
      int f0 = -2, f1 = -1;
      if (t0 > t1) {
        std::swap(t0, t1);
        std::swap(f0, f1);
      }
      if (t0 > t_enter) {
        t_enter = t0;
        face = f0;
      }
      t_exit = std::min(t_exit, t1);
    } else if (cz < p.zmin || cz > p.zmax) {
      return;
    }
    if (t_enter > t_exit) return;
    for (int i = 0; i < 4; ++i) {
      const float denom = p.nx[i] * dx + p.ny[i] * dy;
      const float num = p.off[i] - (p.nx[i] * cx + p.ny[i] * cy);
      if (denom == 0.0f) {
        if (num < 0) return;
        continue;
      }
      const float t = num / denom;
      if (denom < 0) {
        if (t > t_enter) {
          t_enter = t;
          face = i;
        }
      } else {
        t_exit = std::min(t_exit, t);
      }
      if (t_enter > t_exit) return;
    }
    if (face == -3) return;  // the camera is inside the prism
    hit->t = t_enter;
    hit->kind = 2;
    hit->id = id;
    if (face >= 0) {
      hit->nx = p.nx[face];
      hit->ny = p.ny[face];
      hit->nz = 0;
    } else {
      hit->nx = hit->ny = 0;
      hit->nz = face == -1 ? 1.0f : -1.0f;
    }
  }

  static void IntersectCircle(float ccx, float ccy, float r, float zmin, float zmax, int kind,
                              int id, float cx, float cy, float cz, float dx, float dy, float dz,
                              Hit* hit) {
    const float ox = cx - ccx, oy = cy - ccy;
    const float a = dx * dx + dy * dy;
    float t_enter = 1e-4f, t_exit = hit->t;
    int face = -3;
    if (a < 1e-18f) {
      if (ox * ox + oy * oy > r * r) return;
    } else {
      const float b = ox * dx + oy * dy;
      const float c = ox * ox + oy * oy - r * r;
      const float disc = b * b - a * c;
      if (disc < 0) return;
      const float sq = std::sqrt(disc);
      const float t0 = (-b - sq) / a, t1 = (-b + sq) / a;
      if (t0 > t_enter) {
        t_enter = t0;
        face = 0;
      }
      t_exit = std::min(t_exit, t1);
      if (t_enter > t_exit) return;
    }
    if (std::abs(dz) > 1e-12f) {
      float t0 = (zmin - cz) / dz, t1 = (zmax - cz) / dz;
      int f0 = -2, f1 = -1;
      if (t0 > t1) {
        std::swap(t0, t1);
        std::swap(f0, f1);
      }
      if (t0 > t_enter) {
        t_enter = t0;
        face = f0;
      }
      t_exit = std::min(t_exit, t1);
    } else if (cz < zmin || cz > zmax) {
      return;
    }
    if (t_enter > t_exit || face == -3) return;
    hit->t = t_enter;
    hit->kind = kind;
    hit->id = id;
    if (face == 0) {
      const float px = ox + t_enter * dx, py = oy + t_enter * dy;
      const float inv = 1.0f / std::max(1e-6f, std::sqrt(px * px + py * py));
      hit->nx = px * inv;
      hit->ny = py * inv;
      hit->nz = 0;
    } else {
      hit->nx = hit->ny = 0;
      hit->nz = face == -1 ? 1.0f : -1.0f;
    }
  }

  // The straightforward renderer: per pixel, every candidate primitive (all of them when
  // `brute`), every light. The reference the fast path is checked against.
  RenderOutput RenderReference(const Pose2& T_world_base, double time_s,
                               const std::vector<Point2>& persons, bool brute) const {
    RenderOutput out;
    out.labels.create(height, width, CV_8UC1);
    out.depth_m.create(height, width, CV_32F);
    out.floor_xy_m.create(height, width, CV_32FC2);
    cv::Mat radiance(height, width, CV_8UC3);
    const double cyaw = std::cos(T_world_base.yaw_rad), syaw = std::sin(T_world_base.yaw_rad);
    const Point2 cam_xy = T_world_base * Point2{cam_base.x(), cam_base.y()};
    const float cx = static_cast<float>(cam_xy.x), cy = static_cast<float>(cam_xy.y);
    const float cz = static_cast<float>(cam_base.z());
    const float rc = static_cast<float>(cyaw), rs = static_cast<float>(syaw);
    const float max_range2 = static_cast<float>(options.max_range_m * options.max_range_m);
    const float bx0 = static_cast<float>(world.bounds_min.x),
                by0 = static_cast<float>(world.bounds_min.y);
    const float bx1 = static_cast<float>(world.bounds_max.x),
                by1 = static_cast<float>(world.bounds_max.y);

    const std::size_t np = scene.prisms.size(), nc = scene.circles.size();
    std::vector<std::uint32_t> stamp(np + nc, 0);
    std::uint32_t tile_stamp = 0;
    std::vector<int> cand_prisms, cand_circles, cand_people;
    std::vector<int> cells;
    std::vector<int> spec_lights;
    if (brute) {
      for (std::size_t i = 0; i < np; ++i) cand_prisms.push_back(static_cast<int>(i));
      for (std::size_t i = 0; i < nc; ++i) cand_circles.push_back(static_cast<int>(i));
      for (std::size_t i = 0; i < persons.size(); ++i) cand_people.push_back(static_cast<int>(i));
    }
    const auto& lights = world.lighting.lights;
    const float ambient = static_cast<float>(world.lighting.ambient);
    const float darkening = static_cast<float>(world.lighting.base_darkening);
    const float dark_inv = 1.0f / static_cast<float>(world.lighting.base_darkening_m);
    const float exposure = static_cast<float>(options.exposure);

    for (int ty = 0; ty < tiles_y; ++ty) {
      for (int tx = 0; tx < tiles_x; ++tx) {
        const TileInfo& tile = tiles[static_cast<std::size_t>(ty) * tiles_x + tx];
        if (!brute) {
          ++tile_stamp;
          cand_prisms.clear();
          cand_circles.clear();
          cand_people.clear();
          index.CellsInPolygon(TileRegion(tile, cam_xy, T_world_base.yaw_rad), &cells);
          for (int cell : cells) {
            for (const std::int32_t* it = index.cell_begin(cell); it != index.cell_end(cell);
                 ++it) {
              const std::int32_t id = *it;
              const std::size_t slot = id >= 0 ? static_cast<std::size_t>(id) : np + ~id;
              if (stamp[slot] == tile_stamp) continue;
              stamp[slot] = tile_stamp;
              if (id >= 0) {
                cand_prisms.push_back(id);
              } else {
                cand_circles.push_back(~id);
              }
            }
          }
          for (std::size_t i = 0; i < persons.size(); ++i) {
            if (Distance(persons[i], cam_xy) - world.people[i].radius_m <= tile.range)
              cand_people.push_back(static_cast<int>(i));
          }
        }
        // Lights whose floor highlight can fall in this tile. With M the light mirrored by the
        // floor and P a floor point on the pixel ray d, the angle between the mirrored view ray
        // and the light direction equals angle(d, PM) >= angle(d, CM) (exterior angle of the
        // triangle C P M), so a highlight (cos > 0.9, 25.9 deg) needs angle(d, CM) < 25.9 deg:
        // an exact cull with the tile's radius added.
        spec_lights.clear();
        if (scene.shades[0].gloss > 0) {
          const float wx = rc * tile.cdx - rs * tile.cdy, wy = rs * tile.cdx + rc * tile.cdy;
          const float cos_lim = std::cos(std::min(
              3.1f, DegToRadF(25.9f) + std::acos(std::clamp(tile.cos_radius, -1.0f, 1.0f))));
          for (std::size_t li = 0; li < lights.size(); ++li) {
            const float mx = static_cast<float>(lights[li].position.x) - cx;
            const float my = static_cast<float>(lights[li].position.y) - cy;
            const float mz = -static_cast<float>(lights[li].height_m) - cz;
            const float mn = std::sqrt(mx * mx + my * my + mz * mz);
            if ((mx * wx + my * wy + mz * tile.cdz) / mn >= cos_lim)
              spec_lights.push_back(static_cast<int>(li));
          }
        }
        const int u0 = tx * kTile, v0 = ty * kTile;
        const int u1 = std::min(width, u0 + kTile), v1 = std::min(height, v0 + kTile);
        for (int v = v0; v < v1; ++v) {
          std::uint8_t* lab = out.labels.ptr<std::uint8_t>(v);
          float* dep = out.depth_m.ptr<float>(v);
          float* fxy = out.floor_xy_m.ptr<float>(v);
          std::uint8_t* rad = radiance.ptr<std::uint8_t>(v);
          for (int u = u0; u < u1; ++u) {
            const PixelRay& r = rays[static_cast<std::size_t>(v) * width + u];
            const float dx = rc * r.dx - rs * r.dy, dy = rs * r.dx + rc * r.dy, dz = r.dz;
            Hit hit;
            if (dz < 0) {
              const float t = -cz / dz;
              const float px = cx + t * dx, py = cy + t * dy;
              const float hx = px - cx, hy = py - cy;
              if (px >= bx0 && px <= bx1 && py >= by0 && py <= by1 &&
                  hx * hx + hy * hy <= max_range2) {
                hit.t = t;
                hit.kind = 1;
                hit.nz = 1;
              } else {
                hit.t = t;  // nothing under the floor is visible either
                hit.kind = 0;
              }
            }
            const float inv_dz = dz != 0.0f ? 1.0f / dz : 0.0f;
            for (int id : cand_prisms)
              IntersectPrism(fprisms[id], id, cx, cy, cz, dx, dy, dz, inv_dz, &hit);
            for (int id : cand_circles) {
              const Circle& c = scene.circles[id];
              IntersectCircle(static_cast<float>(c.c.x), static_cast<float>(c.c.y),
                              static_cast<float>(c.r), static_cast<float>(c.zmin),
                              static_cast<float>(c.zmax), 3, id, cx, cy, cz, dx, dy, dz, &hit);
            }
            for (int id : cand_people) {
              const Person& p = world.people[id];
              IntersectCircle(static_cast<float>(persons[id].x), static_cast<float>(persons[id].y),
                              static_cast<float>(p.radius_m), 0.0f, static_cast<float>(p.height_m),
                              4, id, cx, cy, cz, dx, dy, dz, &hit);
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
            const Shade* sh;
            float s_coord, t_coord;
            float occlusion = 1.0f;
            float floor_light = 0.0f;
            if (hit.kind == 1) {
              lab[u] = kLabelFloor;
              fxy[2 * u] = px;
              fxy[2 * u + 1] = py;
              sh = &scene.shades[0];
              s_coord = px;
              t_coord = py;
              floor_light = FloorLightAt(px, py);
              for (std::size_t i = 0; i < persons.size(); ++i) {
                const float ex = px - static_cast<float>(persons[i].x);
                const float ey = py - static_cast<float>(persons[i].y);
                const float rr = static_cast<float>(world.people[i].radius_m);
                const float reach = rr + 6.0f / dark_inv;
                if (ex * ex + ey * ey > reach * reach) continue;
                const float d = std::max(0.0f, std::sqrt(ex * ex + ey * ey) - rr);
                occlusion = std::min(occlusion, 1.0f - darkening * std::exp(-d * dark_inv));
              }
            } else {
              lab[u] = kLabelObstacle;
              fxy[2 * u] = fxy[2 * u + 1] = 0;
              sh = hit.kind == 4   ? &person_shades[hit.id]
                   : hit.kind == 2 ? &scene.shades[scene.prisms[hit.id].shade]
                                   : &scene.shades[scene.circles[hit.id].shade];
              if (hit.nz != 0) {
                s_coord = px;
                t_coord = py;
              } else {
                s_coord = -hit.ny * px + hit.nx * py;
                t_coord = pz;
                if (pz * dark_inv < 6.0f) occlusion = 1.0f - darkening * std::exp(-pz * dark_inv);
              }
            }
            bool grout = false;
            const float tex = Texture(*sh, s_coord, t_coord, &grout);
            const std::array<float, 3>& base = grout ? sh->grout_bgr : sh->bgr;
            std::array<float, 3> color = {base[0] * tex, base[1] * tex, base[2] * tex};
            if (hit.kind == 1) {
              for (const auto& sq : world.floor_squares) {
                const float qx = px - static_cast<float>(sq.pose.x);
                const float qy = py - static_cast<float>(sq.pose.y);
                const float half = static_cast<float>(sq.side_m / 2);
                if (std::abs(qx) > half * 1.5f + 0.05f || std::abs(qy) > half * 1.5f + 0.05f)
                  continue;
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
                color = {color[0] + cover * (sb - color[0]), color[1] + cover * (sg - color[1]),
                         color[2] + cover * (sr - color[2])};
              }
            }
            float light = ambient;
            float spec = 0;
            if (hit.kind == 1) {
              light = floor_light;
              if (sh->gloss > 0 && !spec_lights.empty()) {
                // Phong: the view ray mirrored by the floor against the direction to the light;
                // (r . l)^32, rejected without a square root when r . l < 0.9.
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
                  spec += sh->gloss * L.intensity / (1.0f + d2 * L.inv_falloff2) * p;
                }
              }
            } else {
              for (const LightF& L : flights) {
                const float lx = L.x - px, ly = L.y - py, lz = L.z - pz;
                const float cosi_d = lx * hit.nx + ly * hit.ny + lz * hit.nz;
                if (cosi_d <= 0) continue;
                const float d2 = lx * lx + ly * ly + lz * lz;
                light += L.intensity / (1.0f + d2 * L.inv_falloff2) * cosi_d / std::sqrt(d2);
              }
            }
            const float gain = light * occlusion * exposure;
            const float specular = spec * occlusion * exposure;
            for (int ch = 0; ch < 3; ++ch) {
              const float lin = color[ch] * gain + specular;
              const int idx = std::clamp(static_cast<int>(lin * (4096.0f / 1.25f)), 0, 4095);
              rad[i3 + ch] = gamma_lut[idx];
            }
          }
        }
      }
    }

    Finish(radiance, T_world_base, time_s, &out);
    return out;
  }

  // Blur, then sensor noise. Noise: per sample, 16 random bits (a 64-bit LCG per image row,
  // seeded by a hash of the seed, the pose, the time and the row) pick one of 65536 values
  // drawn once from the sum of four uniforms (mean 0, standard deviation noise_sigma), already
  // rounded to whole levels: p + round(n) equals round(p + n) for integer p.
  void Finish(const cv::Mat& radiance, const Pose2& T_world_base, double time_s,
              RenderOutput* out) const {
    if (options.blur_sigma_px > 0) {
      out->bgr = Acquire(height, width, CV_8UC3);
      cv::GaussianBlur(radiance, out->bgr, cv::Size(0, 0), options.blur_sigma_px);
    } else {
      out->bgr = radiance;
    }
    if (options.noise_sigma <= 0) return;
    std::uint64_t seed = SplitMix(options.seed);
    std::uint64_t bits;
    std::memcpy(&bits, &time_s, sizeof bits);
    seed = SplitMix(seed ^ bits);
    for (double v : {T_world_base.x, T_world_base.y, T_world_base.yaw_rad}) {
      std::memcpy(&bits, &v, sizeof bits);
      seed = SplitMix(seed ^ bits);
    }
    const std::int16_t* table = noise_table.data();
    const std::uint8_t* clamp = clamp_lut.data() + kClampOffset;
    const int n = 3 * width;
    std::vector<std::uint16_t> draws(n + 8);
    for (int v = 0; v < height; ++v) {
      AddRowNoise(out->bgr.ptr<std::uint8_t>(v), n, SplitMix(seed + static_cast<std::uint64_t>(v)),
                  table, clamp, draws.data());
    }
  }

  void BuildNoiseTable() {
    noise_table.assign(65536, 0);
    // Sum of four 16-bit uniforms: mean 2, variance 4/12 -> scale to sigma.
    const double scale = options.noise_sigma * std::sqrt(3.0);
    std::uint64_t state = 0x5eed5eed5eedULL;
    for (auto& value : noise_table) {
      const std::uint64_t z = SplitMix(state++);
      const double s4 = static_cast<double>(z & 0xffff) + static_cast<double>((z >> 16) & 0xffff) +
                        static_cast<double>((z >> 32) & 0xffff) + static_cast<double>(z >> 48);
      const double noise = (s4 / 65536.0 - 2.0) * scale;
      value = static_cast<std::int16_t>(
          std::clamp(std::floor(noise + 0.5), -kClampOffset + 0.0, kClampOffset + 0.0));
    }
    noise_table.push_back(0);  // padding: the AVX2 noise pass reads 32 bits at each entry
    clamp_lut.resize(2 * kClampOffset + 256);
    for (int i = 0; i < static_cast<int>(clamp_lut.size()); ++i)
      clamp_lut[i] = static_cast<std::uint8_t>(std::clamp(i - kClampOffset, 0, 255));
  }

  // Per-frame constants of the floor shading.
  struct FloorFrame {
    float cx = 0, cy = 0, cz = 0, cz2 = 0, rc = 1, rs = 0, exposure_q = 1;
    float darkening = 0, dark_inv = 1;
    const std::vector<Point2>* persons = nullptr;
    std::vector<SpecLight> spec;      // lights that make highlights (a glossy floor)
    std::vector<HighlightBox> boxes;  // where each one's highlight can fall
    // Pinhole rows: columns [first, second) of row v whose rays can see light li's highlight,
    // at cone[v * spec.size() + li] (see ConeColumns).
    std::vector<std::pair<int, int>> cone;
  };

  // The columns of row v whose ray d can see a highlight of the light mirrored by the floor at
  // M: with C the camera, the angle between the reflected ray and the light direction equals
  // angle(d, PM) >= angle(d, CM) (the exterior angle of the triangle C P M at P), so a
  // highlight (cos >= 0.9, 25.84 deg) needs angle(d, CM) < 25.84 deg; tested here with 26.5
  // deg and two columns of margin. d = a + u b along a pinhole row, so the condition
  // (d . m)^2 >= cos^2 |d|^2 |m|^2, d . m > 0 holds on an interval of u (a quadratic).
  std::pair<int, int> ConeColumns(int v, float rc, float rs, const Eigen::Vector3d& m) const {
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
    if (A + B * 0.5 * (u0 + u1) <= 0) return {0, 0};  // the cone behind the camera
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
  FloorFrame MakeFloorFrame(float cx, float cy, float cz, float rc, float rs,
                            const std::vector<Point2>& persons) const {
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
  PixelRay WorldRay(int u, int v, float rc, float rs) const {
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

  LightMapView LightMap() const {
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
  void ShadeFloorRow(const FloorFrame& f, int v, const RenderOutput& out, cv::Mat& radiance,
                     ShadeBatch& run) const {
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
  void ShadeFloorChunk(const FloorFrame& f, int v, int u0, int n, const float* dep,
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
        AddHighlight(f.spec[li], run.px + ia, run.py + ia, ib - ia, f.cx, f.cy, f.cz2,
                     run.spec + ia);
    }
    FloorIndices(run, n, f.exposure_q);
    for (int i = 0; i < n; ++i) {
      rad[3 * i] = gamma_lut[run.i0[i]];
      rad[3 * i + 1] = gamma_lut[run.i1[i]];
      rad[3 * i + 2] = gamma_lut[run.i2[i]];
    }
  }

  // Blends a floor square into the chunk's colours, anti-aliased over the pixel's footprint.
  void AddSquare(const FloorFrame& f, const FloorSquareF& sq, int v, int u0, int n,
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
  void DarkenAroundPerson(const FloorFrame& f, std::size_t p, int n, ShadeBatch& run) const {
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

  // Records an obstacle pixel for ShadeObstacles: its point, normal, texture colour (plain
  // textures later, in one pass) and the darkening near the floor.
  void AddObstaclePixel(const Hit& hit, float px, float py, float pz, std::uint8_t* out,
                        ShadeBatch* b, int* n) const {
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
  void ShadeObstacles(ShadeBatch* b, int n, float exposure_q) const {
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

  // The fast path. The same arithmetic as RenderReference for every hit and shade (so the
  // output is the same but for exact ties between primitives), with the work culled:
  //  - per tile, candidates carry camera-relative constants and a lower bound of the depth t at
  //    which any ray of the tile can reach them; sorted by it, a pixel stops at the first
  //    candidate beyond its nearest hit so far (usually the floor): near floor pixels test
  //    nothing; a pinhole tile row whose ray fan clears every such candidate is all floor
  //    (RowMissesCandidates);
  //  - the floor is shaded after the geometry of each row of tiles, in runs of floor pixels
  //    (ShadeFloorChunk): each light's highlight only over the columns of a row that can
  //    reach its rectangle and lie in its view cone (MakeFloorFrame), people's foot darkening
  //    and floor squares only in runs near them;
  //  - obstacle pixels are lit per tile in one pass per light (ShadeObstacles).
  RenderOutput RenderFast(const Pose2& T_world_base, double time_s,
                          const std::vector<Point2>& persons) const {
    RenderOutput out;
    out.labels = Acquire(height, width, CV_8UC1);
    out.depth_m = Acquire(height, width, CV_32F);
    out.floor_xy_m = Acquire(height, width, CV_32FC2);
    cv::Mat radiance = Acquire(height, width, CV_8UC3);
    const double cyaw = std::cos(T_world_base.yaw_rad), syaw = std::sin(T_world_base.yaw_rad);
    const Point2 cam_xy = T_world_base * Point2{cam_base.x(), cam_base.y()};
    const float cx = static_cast<float>(cam_xy.x), cy = static_cast<float>(cam_xy.y);
    const float cz = static_cast<float>(cam_base.z());
    const float rc = static_cast<float>(cyaw), rs = static_cast<float>(syaw);
    const float max_range2 = static_cast<float>(options.max_range_m * options.max_range_m);
    const float bx0 = static_cast<float>(world.bounds_min.x),
                by0 = static_cast<float>(world.bounds_min.y);
    const float bx1 = static_cast<float>(world.bounds_max.x),
                by1 = static_cast<float>(world.bounds_max.y);
    const std::size_t np = scene.prisms.size(), nc = scene.circles.size();

    // Per frame: camera-relative constants of every primitive the tiles may gather.
    std::vector<std::uint32_t> stamp(np + nc, 0);
    std::uint32_t tile_stamp = 0;
    std::vector<CandPrism> cand_prisms;
    std::vector<CandCircle> cand_circles;
    std::vector<int> cells;
    const FloorFrame floor = MakeFloorFrame(cx, cy, cz, rc, rs, persons);
    const float exposure_q = floor.exposure_q;
    auto run = std::make_unique<ShadeBatch>();
    auto obstacles = std::make_unique<ShadeBatch>();  // of the current tile

    for (int ty = 0; ty < tiles_y; ++ty) {
      for (int tx = 0; tx < tiles_x; ++tx) {
        const TileInfo& tile = tiles[static_cast<std::size_t>(ty) * tiles_x + tx];
        ++tile_stamp;
        cand_prisms.clear();
        cand_circles.clear();
        const std::vector<Point2> region = TileRegion(tile, cam_xy, T_world_base.yaw_rad);
        index.CellsInPolygon(region, &cells);
        const float lb_scale = (1.0f - 1e-3f) / tile.max_hor;
        for (int cell : cells) {
          for (const std::int32_t* it = index.cell_begin(cell); it != index.cell_end(cell); ++it) {
            const std::int32_t id = *it;
            const std::size_t slot = id >= 0 ? static_cast<std::size_t>(id) : np + ~id;
            if (stamp[slot] == tile_stamp) continue;
            stamp[slot] = tile_stamp;
            if (id >= 0) {
              const PrismF& p = fprisms[id];
              CandPrism c;
              c.z0 = p.zmin - cz;
              c.z1 = p.zmax - cz;
              float outside = 0;  // max signed distance outside an edge <= the distance
              for (int i = 0; i < 4; ++i) {
                c.nx[i] = p.nx[i];
                c.ny[i] = p.ny[i];
                c.num[i] = p.off[i] - (p.nx[i] * cx + p.ny[i] * cy);
                outside = std::max(outside, -c.num[i]);
              }
              c.lb = outside * lb_scale;
              c.id = id;
              cand_prisms.push_back(c);
            } else {
              const Circle& ci = scene.circles[~id];
              cand_circles.push_back(
                  MakeCandCircle(static_cast<float>(ci.c.x), static_cast<float>(ci.c.y),
                                 static_cast<float>(ci.r), static_cast<float>(ci.zmin),
                                 static_cast<float>(ci.zmax), 3, ~id, cx, cy, cz, lb_scale));
            }
          }
        }
        for (std::size_t i = 0; i < persons.size(); ++i) {
          if (Distance(persons[i], cam_xy) - world.people[i].radius_m <= tile.range) {
            const Person& p = world.people[i];
            cand_circles.push_back(
                MakeCandCircle(static_cast<float>(persons[i].x), static_cast<float>(persons[i].y),
                               static_cast<float>(p.radius_m), 0.0f, static_cast<float>(p.height_m),
                               4, static_cast<int>(i), cx, cy, cz, lb_scale));
          }
        }
        std::sort(cand_prisms.begin(), cand_prisms.end(),
                  [](const CandPrism& a, const CandPrism& b) { return a.lb < b.lb; });
        std::sort(cand_circles.begin(), cand_circles.end(),
                  [](const CandCircle& a, const CandCircle& b) { return a.lb < b.lb; });
        const CandPrism* const pbeg = cand_prisms.data();
        const CandPrism* const pend = pbeg + cand_prisms.size();
        const CandCircle* const cbeg = cand_circles.data();
        const CandCircle* const cend = cbeg + cand_circles.size();
        int n_obstacles = 0;

        const int u0 = tx * kTile, v0 = ty * kTile;
        const int u1 = std::min(width, u0 + kTile), v1 = std::min(height, v0 + kTile);
        for (int v = v0; v < v1; ++v) {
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
              return px >= bx0 && px <= bx1 && py >= by0 && py <= by1 &&
                     hx * hx + hy * hy <= max_range2;
            };
            const std::array<float, 4> fan = {t * (ax + u0 * bx), t * (ay + u0 * by),
                                              t * (ax + (u1 - 1) * bx), t * (ay + (u1 - 1) * by)};
            if (RowMissesCandidates(fan, t, pbeg, pend, cbeg, cend) && floor_inside(u0) &&
                floor_inside(u1 - 1)) {
              FloorSpan(u0, u1, t, cx, cy, ax, ay, bx, by, lab, dep, fxy);
              continue;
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
              const bool inside = (px >= bx0) & (px <= bx1) & (py >= by0) & (py <= by1) &
                                  (hx * hx + hy * hy <= max_range2);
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
            AddObstaclePixel(hit, px, py, pz, rad + i3, obstacles.get(), &n_obstacles);
          }
        }
        ShadeObstacles(obstacles.get(), n_obstacles, exposure_q);
      }
      // The floor of this row of tiles, now that its labels and floor points are known.
      for (int v = ty * kTile; v < std::min(height, (ty + 1) * kTile); ++v)
        ShadeFloorRow(floor, v, out, radiance, *run);
    }
    Finish(radiance, T_world_base, time_s, &out);
    return out;
  }

  std::vector<Point2> PeopleAt(double time_s) const {
    std::vector<Point2> out;
    for (const auto& p : world.people) out.push_back(PersonPositionAt(p, time_s));
    return out;
  }
};

Renderer::Renderer(const World& world, const SimCameraOptions& options)
    : impl_(std::make_unique<Impl>(world, options)) {}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

RenderOutput Renderer::Render(const Pose2& T_world_base, double time_s) const {
  return impl_->RenderFast(T_world_base, time_s, impl_->PeopleAt(time_s));
}

RenderOutput Renderer::Render(const Pose2& T_world_base, double time_s,
                              const std::vector<Point2>& person_positions) const {
  FLOORNAV_CHECK(person_positions.size() == impl_->world.people.size());
  return impl_->RenderFast(T_world_base, time_s, person_positions);
}

const SimCameraOptions& Renderer::options() const { return impl_->options; }

RenderOutput Renderer::RenderBruteForce(const Pose2& T_world_base, double time_s) const {
  return impl_->RenderReference(T_world_base, time_s, impl_->PeopleAt(time_s), true);
}

const World& Renderer::world() const { return impl_->world; }

}  // namespace floornav::sim
