// Phase 1 on 10 images (target: < 50 ms) against cv::findHomography + its LM refinement on the
// same points; the whole-image 768x512 lookup (target: < 5 ms) against a per-pixel
// cv::perspectiveTransform.
#include <benchmark/benchmark.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <random>

#include "floornav/camera/calibration.h"
#include "floornav/camera/floor_lookup.h"
#include "floornav/camera/testing/synthetic_floor.h"

namespace floornav::camera {
namespace {

std::vector<std::vector<Point2>> TenViews() {
  const Eigen::Matrix3d H = testing::TrueHImageBase(testing::SyntheticMount{});
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0, 0.1);
  std::vector<std::vector<Point2>> views;
  for (int k = 0; k < 10; ++k) {
    const Pose2 square{0.8 + 0.12 * k, -0.3 + 0.07 * k, 0.25 * k};
    std::vector<Point2> v;
    for (const auto& m : ModelPoints(TargetDescription::Square(0.21))) {
      v.push_back(testing::ProjectBase(H, square * m) + Point2{n(rng), n(rng)});
    }
    views.push_back(v);
  }
  return views;
}

void BM_Phase1TenImages(benchmark::State& state) {
  const auto views = TenViews();
  const auto target = TargetDescription::Square(0.21);
  for (auto _ : state) {
    auto fit = CalibrateFloor(target, views);
    benchmark::DoNotOptimize(fit);
  }
}
BENCHMARK(BM_Phase1TenImages)->Name("phase1_10_images")->Unit(benchmark::kMillisecond);

// The peer: OpenCV's homography (least squares + LM refinement) on the same 40 points, with
// their floor positions known (which phase 1 does not need).
void BM_Phase1TenImagesPeer(benchmark::State& state) {
  const auto views = TenViews();
  std::vector<cv::Point2f> src, dst;
  for (int k = 0; k < 10; ++k) {
    const Pose2 square{0.8 + 0.12 * k, -0.3 + 0.07 * k, 0.25 * k};
    const auto model = ModelPoints(TargetDescription::Square(0.21));
    for (int j = 0; j < 4; ++j) {
      const Point2 f = square * model[j];
      src.emplace_back(f.x, f.y);
      dst.emplace_back(views[k][j].x, views[k][j].y);
    }
  }
  for (auto _ : state) {
    cv::Mat H = cv::findHomography(src, dst, 0);
    benchmark::DoNotOptimize(H);
  }
}
BENCHMARK(BM_Phase1TenImagesPeer)->Name("phase1_10_images.peer")->Unit(benchmark::kMillisecond);

FloorCamera BenchCamera() {
  auto cam = MakeFloorCamera(768, 512, testing::TrueHImageBase(testing::SyntheticMount{}),
                             Pose2{0.3, 0.02, 0.01});
  return *cam;
}

void BM_FloorLookup(benchmark::State& state) {
  const FloorCamera cam = BenchCamera();
  for (auto _ : state) {
    FloorLookup lut = BuildFloorLookup(cam);
    benchmark::DoNotOptimize(lut.base_xy.data);
  }
}
BENCHMARK(BM_FloorLookup)->Name("floor_lookup_768x512")->Unit(benchmark::kMillisecond);

void BM_FloorLookupPeer(benchmark::State& state) {
  const FloorCamera cam = BenchCamera();
  const Eigen::Matrix3d A = BaseFromPixelMatrix(cam);
  cv::Mat M(3, 3, CV_64F);
  for (int i = 0; i < 9; ++i) M.at<double>(i / 3, i % 3) = A(i / 3, i % 3);
  std::vector<cv::Point2f> pixels;
  pixels.reserve(768 * 512);
  for (int v = 0; v < 512; ++v) {
    for (int u = 0; u < 768; ++u) pixels.emplace_back(u, v);
  }
  std::vector<cv::Point2f> out;
  for (auto _ : state) {
    cv::perspectiveTransform(pixels, out, M);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_FloorLookupPeer)->Name("floor_lookup_768x512.peer")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace floornav::camera
