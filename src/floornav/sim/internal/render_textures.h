// Procedural surface textures of the renderer and the hashes they draw from: value noise,
// speckle, carpet, tiles with grout, planks. Pure functions of the surface coordinates, so a
// surface looks the same from every pose; inline because every shaded pixel calls them.
#pragma once

#include <cmath>
#include <cstdint>

#include "floornav/sim/internal/scene.h"

namespace floornav::sim::internal {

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
    case kPlain:
      return 1.0f + k * (ValueNoise(s * 2.0f, t * 2.0f, 7) - 0.5f);
    case kSpeckle: {
      const float g = sh.scale_m / 30.0f;
      const float v = Hash01(FloorInt(s / g), FloorInt(t / g), 11);
      return 1.0f + 2.0f * k * (v - 0.5f);
    }
    case kCarpet: {
      const float g = sh.scale_m / 30.0f;
      const float v = Hash01(FloorInt(s / g), FloorInt(t / g), 13);
      const float blot = ValueNoise(s / sh.scale_m, t / sh.scale_m, 17);
      return 1.0f + 1.4f * k * (v - 0.5f) + 1.2f * k * (blot - 0.5f);
    }
    case kTiles: {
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
    case kPlanks: {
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

}  // namespace floornav::sim::internal
