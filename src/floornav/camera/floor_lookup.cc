#include "floornav/camera/floor_lookup.h"

#include <cmath>

namespace floornav::camera {

FloorLookup BuildFloorLookup(const FloorCamera& camera, double max_range_m) {
  FloorLookup lut;
  lut.width_px = camera.width_px;
  lut.height_px = camera.height_px;
  lut.base_xy.create(camera.height_px, camera.width_px, CV_32FC2);
  lut.valid.create(camera.height_px, camera.width_px, CV_8U);
  const Eigen::Matrix3d A = BaseFromPixelMatrix(camera);
  const double max_r2 = max_range_m * max_range_m;
  for (int v = 0; v < camera.height_px; ++v) {
    auto* xy = lut.base_xy.ptr<cv::Vec2f>(v);
    auto* ok = lut.valid.ptr<std::uint8_t>(v);
    if (!camera.lens) {
      // Incremental along the row: q(u) = q(0) + u * A.col(0).
      const double a0 = A(0, 0), a1 = A(1, 0), a2 = A(2, 0);
      double qx = A(0, 1) * v + A(0, 2), qy = A(1, 1) * v + A(1, 2), qz = A(2, 1) * v + A(2, 2);
      for (int u = 0; u < camera.width_px; ++u, qx += a0, qy += a1, qz += a2) {
        if (qz > 1e-12) {
          const double inv = 1.0 / qz;
          const double x = qx * inv, y = qy * inv;
          if (x * x + y * y <= max_r2) {
            xy[u] = cv::Vec2f(static_cast<float>(x), static_cast<float>(y));
            ok[u] = 255;
            continue;
          }
        }
        xy[u] = cv::Vec2f(0, 0);
        ok[u] = 0;
      }
    } else {
      for (int u = 0; u < camera.width_px; ++u) {
        const Point2 p = UndistortPixel(*camera.lens, Point2{double(u), double(v)});
        const Eigen::Vector3d q = A * Eigen::Vector3d(p.x, p.y, 1);
        if (q.z() > 1e-12) {
          const double x = q.x() / q.z(), y = q.y() / q.z();
          if (x * x + y * y <= max_r2) {
            xy[u] = cv::Vec2f(static_cast<float>(x), static_cast<float>(y));
            ok[u] = 255;
            continue;
          }
        }
        xy[u] = cv::Vec2f(0, 0);
        ok[u] = 0;
      }
    }
  }
  return lut;
}

}  // namespace floornav::camera
