// The shading passes of internal/render_shading.h. Hot loops get an AVX2 clone next to the
// baseline x86-64 code, picked at load time (GCC function multiversioning). AVX2 without FMA:
// the clones compute the same bits as the baseline. Off under the sanitizers (ifunc resolvers
// run before their runtime).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "floornav/sim/internal/render_shading.h"
#include "floornav/sim/internal/render_textures.h"
#include "floornav/sim/renderer.h"

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && \
    !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define FLOORNAV_SIM_SIMD __attribute__((target_clones("avx2", "default")))
#define FLOORNAV_SIM_X86_AVX2 1
#else
#define FLOORNAV_SIM_SIMD
#define FLOORNAV_SIM_X86_AVX2 0
#endif

namespace floornav::sim::internal {
namespace {

inline std::int32_t Bits(float x) { return std::bit_cast<std::int32_t>(x); }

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

}  // namespace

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
    // All ones when dot > 0 and dot2 >= 0.81 qd2, else zero (integer masks keep it branchless).
    const std::int32_t positive = static_cast<std::int32_t>(Bits(dot) > 0);
    const std::int32_t inside_cone = static_cast<std::int32_t>(Bits(dot2) >= Bits(0.81f * qd2));
    const std::int32_t keep = -(positive & inside_cone);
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

void AddDiffuse(const LightF& L, const ShadeBatch& b, int n, float* light) {
#if FLOORNAV_SIM_X86_AVX2
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) return AddDiffuseAvx2(L, b, n, light);
#endif
  AddDiffuseScalar(L, b, 0, n, light);
}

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

}  // namespace floornav::sim::internal
