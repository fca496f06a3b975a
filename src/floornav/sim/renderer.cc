// The renderer's set-up (camera rays, tiles and their view wedges, the distance field and the
// light map, the noise and gamma tables), its image buffers, the blur and sensor noise shared
// by both renderers, and the public API. The renderers: render/reference_renderer.cc and
// render/fast_renderer.cc.
#include "floornav/sim/renderer.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "floornav/core/check.h"
#include "floornav/sim/internal/render_shading.h"
#include "floornav/sim/internal/render_textures.h"
#include "floornav/sim/internal/renderer_impl.h"
#include "floornav/sim/internal/scene.h"

namespace floornav::sim {

using internal::AddRowNoise;
using internal::FloorSquareF;
using internal::kTile;
using internal::PixelRay;
using internal::PrismF;
using internal::SplitMix;
using internal::TileInfo;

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

Renderer::Impl::Impl(const World& w, const SimCameraOptions& o) : world(w), options(o) {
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

void Renderer::Impl::BuildRays() {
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

void Renderer::Impl::BuildTiles() {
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

void Renderer::Impl::BuildDistanceField() {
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

void Renderer::Impl::BuildLightMap() {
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

// A rows x cols image of `type`, reusing a pooled buffer nobody else holds.
cv::Mat Renderer::Impl::Acquire(int rows, int cols, int type) const {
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

// Wedge polygon (world frame) covering what a tile can see.
std::vector<Point2> Renderer::Impl::TileRegion(const TileInfo& t, Point2 c, double yaw) const {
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

// Blur, then sensor noise. Noise: per sample, 16 random bits (a 64-bit LCG per image row,
// seeded by a hash of the seed, the pose, the time and the row) pick one of 65536 values
// drawn once from the sum of four uniforms (mean 0, standard deviation noise_sigma), already
// rounded to whole levels: p + round(n) equals round(p + n) for integer p.
void Renderer::Impl::Finish(const cv::Mat& radiance, const Pose2& T_world_base, double time_s,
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

void Renderer::Impl::BuildNoiseTable() {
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

std::vector<Point2> Renderer::Impl::PeopleAt(double time_s) const {
  std::vector<Point2> out;
  for (const auto& p : world.people) out.push_back(PersonPositionAt(p, time_s));
  return out;
}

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

RenderOutput Renderer::RenderWithGridIndex(const Pose2& T_world_base, double time_s) const {
  return impl_->RenderReference(T_world_base, time_s, impl_->PeopleAt(time_s), false);
}

const World& Renderer::world() const { return impl_->world; }

}  // namespace floornav::sim
