#include "floornav/camera/testing/synthetic_floor.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>

namespace floornav::camera::testing {

Eigen::Matrix3d TrueHImageBase(const SyntheticMount& m) {
  const double th = DegToRad(m.pitch_deg), ps = DegToRad(m.yaw_deg), ro = DegToRad(m.roll_deg);
  // Camera axes in base_link for a camera looking along base x: z forward-down, x right, y down.
  const Eigen::Vector3d fwd(std::cos(ps), std::sin(ps), 0), left(-std::sin(ps), std::cos(ps), 0),
      up(0, 0, 1);
  Eigen::Vector3d z = std::cos(th) * fwd - std::sin(th) * up;
  Eigen::Vector3d y = -std::sin(th) * fwd - std::cos(th) * up;
  Eigen::Vector3d x = -left;
  // Roll about the optical axis.
  const Eigen::Vector3d xr = std::cos(ro) * x + std::sin(ro) * y;
  const Eigen::Vector3d yr = -std::sin(ro) * x + std::cos(ro) * y;
  Eigen::Matrix3d R;
  R.row(0) = xr.transpose();
  R.row(1) = yr.transpose();
  R.row(2) = z.transpose();
  Eigen::Matrix3d M;
  M << 1, 0, -m.position_base.x, 0, 1, -m.position_base.y, 0, 0, -m.height_m;
  Eigen::Matrix3d K;
  K << m.focal_px, 0, 0.5 * (m.width_px - 1), 0, m.focal_px, 0.5 * (m.height_px - 1), 0, 0, 1;
  return K * R * M;
}

Point2 ProjectBase(const Eigen::Matrix3d& H, Point2 p) {
  const Eigen::Vector3d q = H * Eigen::Vector3d(p.x, p.y, 1);
  return {q.x() / q.z(), q.y() / q.z()};
}

namespace {

double Hash(int a, int b, std::uint64_t seed) {
  std::uint64_t h = seed * 0x9E3779B97F4A7C15ull ^
                    (static_cast<std::uint64_t>(a) * 0xBF58476D1CE4E5B9ull) ^
                    (static_cast<std::uint64_t>(b) * 0x94D049BB133111EBull);
  h ^= h >> 31;
  h *= 0xD6E8FEB86659FD93ull;
  h ^= h >> 32;
  return (h & 0xFFFFFF) / double(0xFFFFFF);
}

// Grey value of the floor point (metres in base_link); in [0, 255].
double FloorValue(const FloorScene& s, Point2 p) {
  for (const Pose2& sq : s.squares) {
    const Point2 q = Inverse(sq) * p;
    if (q.x >= 0 && q.y >= 0 && q.x <= s.side_m && q.y <= s.side_m) {
      if (s.dirt) {
        const Point2 c1{0.3 * s.side_m, 0.6 * s.side_m}, c2{0.7 * s.side_m, 0.25 * s.side_m};
        if (Distance(q, c1) < 0.02 || Distance(q, c2) < 0.012) return 160;
      }
      return 235;
    }
  }
  if (s.chessboard) {
    const Point2 q = Inverse(s.chessboard_pose) * p;
    const double x = q.x / s.side_m + 1, y = q.y / s.side_m + 1;  // corner (0,0) inner
    if (x >= -0.6 && y >= -0.6 && x <= s.cols + 1.6 && y <= s.rows + 1.6) {
      if (x < 0 || y < 0 || x > s.cols + 1 || y > s.rows + 1) return 240;  // white margin
      const int ix = static_cast<int>(std::floor(x)), iy = static_cast<int>(std::floor(y));
      return ((ix + iy) % 2 == 0) ? 25 : 230;
    }
  }
  // Tiles with grout and speckle: a texture the detector must ignore.
  const double tile = 0.3;
  const double fx = p.x / tile - std::floor(p.x / tile), fy = p.y / tile - std::floor(p.y / tile);
  const int tx = static_cast<int>(std::floor(p.x / tile)),
            ty = static_cast<int>(std::floor(p.y / tile));
  double v = 95 + 0.6 * s.texture * (Hash(tx, ty, s.seed) - 0.5);
  if (fx < 0.02 || fy < 0.02) v -= 30;
  const int cx = static_cast<int>(std::floor(p.x / 0.01)),
            cy = static_cast<int>(std::floor(p.y / 0.01));
  v += s.texture * (Hash(cx, cy, s.seed + 7) - 0.5);
  return std::clamp(v, 0.0, 255.0);
}

}  // namespace

cv::Mat RenderFloor(const Eigen::Matrix3d& H, int width_px, int height_px, const FloorScene& s) {
  const Eigen::Matrix3d G = H.inverse();
  cv::Mat img(height_px, width_px, CV_8UC3);
  std::mt19937_64 rng(s.seed);
  std::normal_distribution<double> noise(0, s.noise_sigma);
  constexpr int kSub = 4;
  const double w_ref = (G * Eigen::Vector3d(0.5 * width_px, height_px - 1, 1)).z();
  for (int v = 0; v < height_px; ++v) {
    for (int u = 0; u < width_px; ++u) {
      auto sample = [&](double uu, double vv) {
        const Eigen::Vector3d q = G * Eigen::Vector3d(uu, vv, 1);
        if (q.z() * w_ref <= 0) return 170.0;  // above the horizon: a wall
        return FloorValue(s, {q.x() / q.z(), q.y() / q.z()});
      };
      // 2x2 samples; 4x4 where they disagree (an edge crosses the pixel).
      double lo = 1e9, hi = -1e9, sum = 0;
      for (int a = 0; a < 2; ++a) {
        for (int b = 0; b < 2; ++b) {
          const double x = sample(u - 0.25 + 0.5 * a, v - 0.25 + 0.5 * b);
          lo = std::min(lo, x);
          hi = std::max(hi, x);
          sum += x;
        }
      }
      int n = 4;
      if (hi - lo > 20) {
        sum = 0;
        n = 0;
        for (int a = 0; a < kSub; ++a) {
          for (int b = 0; b < kSub; ++b) {
            sum += sample(u - 0.5 + (a + 0.5) / kSub, v - 0.5 + (b + 0.5) / kSub);
            ++n;
          }
        }
      }
      const double light = 1.0 + s.light_gradient * ((double(u) / width_px - 0.5) +
                                                     0.5 * (double(v) / height_px - 0.5));
      const double val = std::clamp(sum / n * light + noise(rng), 0.0, 255.0);
      const auto g = static_cast<std::uint8_t>(std::lround(val));
      img.at<cv::Vec3b>(v, u) = cv::Vec3b(g, static_cast<std::uint8_t>(std::min(255, g + 3)),
                                          static_cast<std::uint8_t>(std::max(0, g - 4)));
    }
  }
  return img;
}

}  // namespace floornav::camera::testing
