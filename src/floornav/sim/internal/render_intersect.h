// Ray-primitive intersection of the renderer: the per-pixel ray, the float forms of the
// scene's primitives (prisms with a quadrilateral footprint, vertical circles), a tile's
// candidates with camera-relative constants, and the nearest-hit tests against each. Both
// renderers use these; inline because every pixel runs them.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

namespace floornav::sim::internal {

inline constexpr int kTile = 16;  // pixels per side of a tile
constexpr float DegToRadF(float d) { return d * 3.14159265f / 180.0f; }
inline constexpr float kInf = std::numeric_limits<float>::infinity();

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

// Nearest hit with a prism, updating `hit` when nearer.
inline void IntersectPrism(const PrismF& p, int id, float cx, float cy, float cz, float dx,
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

// Nearest hit with a vertical circle (a cylinder between zmin and zmax), updating `hit` when
// nearer; `kind` and `id` go into the hit.
inline void IntersectCircle(float ccx, float ccy, float r, float zmin, float zmax, int kind, int id,
                            float cx, float cy, float cz, float dx, float dy, float dz, Hit* hit) {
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

}  // namespace floornav::sim::internal
