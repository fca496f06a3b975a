// The renderer's state and the split of its work across files:
//   renderer.cc                set-up (rays, tiles, light map, noise table), buffers, Finish
//   render/reference_renderer.cc  RenderReference: every pixel, every candidate, every light
//   render/fast_renderer.cc    RenderFast: sorted tile candidates, obstacle batches
//   render/floor_shading.cc    the fast path's floor: per-frame constants, runs of floor pixels
//   render/shading_kernels.cc  the array passes both of the latter two call
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <mutex>
#include <opencv2/core.hpp>
#include <utility>
#include <vector>

#include "floornav/sim/internal/render_intersect.h"
#include "floornav/sim/internal/render_shading.h"
#include "floornav/sim/internal/scene.h"
#include "floornav/sim/renderer.h"

namespace floornav::sim {

struct Renderer::Impl {
  World world;
  SimCameraOptions options;
  internal::Scene scene;
  internal::GridIndex index;
  std::vector<internal::Shade> person_shades;
  int width = 0, height = 0;
  std::vector<internal::PixelRay> rays;
  // Without distortion: row_rays[v] is the ray of (0, v) and ray_du the change per pixel in u.
  bool affine_rays = false;
  std::vector<internal::PixelRay> row_rays;
  internal::PixelRay ray_du{0, 0, 0};
  int tiles_x = 0, tiles_y = 0;
  std::vector<internal::TileInfo> tiles;
  Eigen::Vector3d cam_base;
  // Distance to the nearest floor-standing static obstacle, for the base darkening.
  cv::Mat dist_field;  // CV_32F, metres
  // Floor brightness without people: ambient + point lights (diffuse) times the darkening at
  // obstacle bases, on the same grid as dist_field (samples at cell centres).
  cv::Mat light_map;  // CV_32F
  std::vector<internal::PrismF> fprisms;
  std::vector<internal::LightF> flights;
  Point2 dist_origin;
  double dist_res = 0.05;
  std::array<std::uint8_t, 4096> gamma_lut{};
  float fx = 1;
  std::vector<internal::FloorSquareF> fsquares;
  float darkening_f = 0, dark_inv_m = 1;  // base darkening: depth and 1 / its length scale
  // Image buffers of earlier frames, reused once the caller has dropped them: a fresh 7 MB of
  // output per frame costs more in page faults than the rendering of the floor.
  mutable std::mutex pool_mutex;
  mutable std::vector<cv::Mat> pool;
  // The light map's lookup constants (LightMap()).
  float lm_inv_res = 1, lm_off_x = 0, lm_off_y = 0, lm_max_x = 0, lm_max_y = 0;
  int lm_last_ix = 0, lm_last_iy = 0;
  const float* lm_data = nullptr;
  std::ptrdiff_t lm_stride = 0;
  static constexpr int kClampOffset = 512;
  std::vector<std::int16_t> noise_table;  // rounded noise values, 65536
  std::vector<std::uint8_t> clamp_lut;    // clamp_lut[kClampOffset + x] = clamp(x, 0, 255)
  Impl(const World& w, const SimCameraOptions& o);

  // ---- Set-up (renderer.cc) ----
  void BuildRays();
  void BuildTiles();
  void BuildDistanceField();
  void BuildLightMap();
  void BuildNoiseTable();
  // A rows x cols image of `type`, reusing a pooled buffer nobody else holds.
  cv::Mat Acquire(int rows, int cols, int type) const;
  // Wedge polygon (world frame) covering what a tile can see.
  std::vector<Point2> TileRegion(const internal::TileInfo& t, Point2 c, double yaw) const;
  // Blur, then sensor noise (see renderer.cc).
  void Finish(const cv::Mat& radiance, const Pose2& T_world_base, double time_s,
              RenderOutput* out) const;
  std::vector<Point2> PeopleAt(double time_s) const;

  // ---- The reference renderer (render/reference_renderer.cc) ----
  struct ReferenceFrame;
  struct ReferenceCandidates;
  // The straightforward renderer: per pixel, every candidate primitive (all of them when
  // `brute`), every light. The reference the fast path is checked against.
  RenderOutput RenderReference(const Pose2& T_world_base, double time_s,
                               const std::vector<Point2>& persons, bool brute) const;
  void GatherReferenceCandidates(const ReferenceFrame& f, const internal::TileInfo& tile,
                                 ReferenceCandidates* c) const;
  void ReferenceSpecLights(const ReferenceFrame& f, const internal::TileInfo& tile,
                           std::vector<int>* spec_lights) const;
  void RenderReferencePixel(const ReferenceFrame& f, const ReferenceCandidates& c,
                            const std::vector<int>& spec_lights, const internal::PixelRay& r, int u,
                            std::uint8_t* lab, float* dep, float* fxy, std::uint8_t* rad) const;
  internal::Hit TraceReference(const ReferenceFrame& f, const ReferenceCandidates& c, float dx,
                               float dy, float dz) const;
  // What shades a hit: its material, texture coordinates, darkening and (floor) light.
  struct ReferenceSurface {
    const internal::Shade* shade = nullptr;
    float s_coord = 0, t_coord = 0;
    float occlusion = 1.0f;
    float floor_light = 0.0f;
  };
  ReferenceSurface ReferenceSurfaceAt(const ReferenceFrame& f, const internal::Hit& hit, float px,
                                      float py, float pz) const;
  void BlendFloorSquares(const internal::Hit& hit, float px, float py, float dx, float dy, float dz,
                         std::array<float, 3>* color) const;
  float FloorHighlight(const internal::Shade& sh, const std::vector<int>& spec_lights, float px,
                       float py, float dx, float dy, float dz) const;
  // Bilinear lookup of the light map (clamped at its border).
  float FloorLightAt(float x, float y) const;

  // ---- The fast renderer (render/fast_renderer.cc) ----
  struct FastFrame;
  struct FastCandidates;
  // The fast path: the output of RenderReference with the work culled (see the file).
  RenderOutput RenderFast(const Pose2& T_world_base, double time_s,
                          const std::vector<Point2>& persons) const;
  void GatherFastCandidates(const FastFrame& f, const internal::TileInfo& tile,
                            FastCandidates* c) const;
  void RenderFastRow(const FastFrame& f, const FastCandidates& c, int v, int u0, int u1,
                     RenderOutput& out, cv::Mat& radiance, internal::ShadeBatch* obstacles,
                     int* n_obstacles) const;
  // Records an obstacle pixel for ShadeObstacles: its point, normal, texture colour (plain
  // textures later, in one pass) and the darkening near the floor.
  void AddObstaclePixel(const internal::Hit& hit, float px, float py, float pz, std::uint8_t* out,
                        internal::ShadeBatch* b, int* n) const;
  // Shades the n obstacle pixels recorded in b: plain texture, ambient + point lights (as in
  // RenderReference), exposure, gamma.
  void ShadeObstacles(internal::ShadeBatch* b, int n, float exposure_q) const;

  // ---- The fast renderer's floor (render/floor_shading.cc) ----
  // Per-frame constants of the floor shading.
  struct FloorFrame {
    float cx = 0, cy = 0, cz = 0, cz2 = 0, rc = 1, rs = 0, exposure_q = 1;
    float darkening = 0, dark_inv = 1;
    const std::vector<Point2>* persons = nullptr;
    std::vector<internal::SpecLight> spec;      // lights that make highlights (a glossy floor)
    std::vector<internal::HighlightBox> boxes;  // where each one's highlight can fall
    // Pinhole rows: columns [first, second) of row v whose rays can see light li's highlight,
    // at cone[v * spec.size() + li] (see ConeColumns).
    std::vector<std::pair<int, int>> cone;
  };
  std::pair<int, int> ConeColumns(int v, float rc, float rs, const Eigen::Vector3d& m) const;
  FloorFrame MakeFloorFrame(float cx, float cy, float cz, float rc, float rs,
                            const std::vector<Point2>& persons) const;
  // The world-frame ray of pixel (u, v), as the geometry pass computes it.
  internal::PixelRay WorldRay(int u, int v, float rc, float rs) const;
  internal::LightMapView LightMap() const;
  // Shades the floor pixels of row v (labels, depths and floor points already written).
  void ShadeFloorRow(const FloorFrame& f, int v, const RenderOutput& out, cv::Mat& radiance,
                     internal::ShadeBatch& run) const;
  // Floor pixels u0 .. u0 + n - 1 of row v, all floor.
  void ShadeFloorChunk(const FloorFrame& f, int v, int u0, int n, const float* dep,
                       const float* fxy, std::uint8_t* rad, internal::ShadeBatch& run) const;
  // Blends a floor square into the chunk's colours, anti-aliased over the pixel's footprint.
  void AddSquare(const FloorFrame& f, const internal::FloorSquareF& sq, int v, int u0, int n,
                 const float* dep, internal::ShadeBatch& run) const;
  // The soft darkening of the floor around a person's feet (people are not in the light map).
  void DarkenAroundPerson(const FloorFrame& f, std::size_t p, int n,
                          internal::ShadeBatch& run) const;
};

}  // namespace floornav::sim
