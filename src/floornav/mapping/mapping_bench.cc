// Mapping benchmarks: one frame into the vote grid (ours vs a pixel-driven lookup table),
// and ROS map files of a 100 m x 100 m map (ours vs OpenCV's PGM codec).
#include <benchmark/benchmark.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "floornav/core/testing/test_support.h"
#include "floornav/mapping/frame_integrator.h"
#include "floornav/mapping/internal/lut_integrator_peer.h"
#include "floornav/mapping/map_io.h"
#include "floornav/mapping/testing/synthetic_camera.h"
#include "floornav/mapping/vote_grid.h"

namespace floornav::mapping {
namespace {

// The simulator's default camera: 768x512, f = 600 px, 0.6 m high, pitched 28 degrees down.
camera::FloorCamera BenchCamera() {
  return testing::MakePinholeFloorCamera(768, 512, 0.6, 0.4887, 600, 0.15);
}

// A room corner 3.5 m ahead with a box on the left: walls, feet and floor in one frame.
cv::Mat BenchMask(const camera::FloorCamera& cam) {
  return testing::MaskFromFloorPredicate(cam, [](Point2 p) {
    const bool box = p.x > 1.8 && p.x < 2.3 && p.y > 0.4 && p.y < 0.9;
    return p.x < 3.5 && std::abs(p.y) < 2.5 && !box;
  });
}

void BM_IntegrateFrame(benchmark::State& state) {
  const auto cam = BenchCamera();
  const cv::Mat mask = BenchMask(cam);
  FrameIntegratorOptions options;
  options.max_range_m = 4.0;
  const FrameIntegrator integrator(cam, options, 0.05);
  VoteGrid grid;
  double yaw = 0;
  for (auto _ : state) {
    yaw += 0.01;  // a new pose each frame, as when driving
    auto stats = integrator.Integrate(mask, Pose2{1.0, 2.0, yaw}, grid);
    benchmark::DoNotOptimize(stats);
  }
  state.SetLabel("768x512, 5 cm, 4 m");
}
BENCHMARK(BM_IntegrateFrame)->Name("IntegrateFrame")->Unit(benchmark::kMicrosecond);

// Peer: pixel-driven with a precomputed pixel-to-floor table (internal/lut_integrator_peer.h),
// each cell voted once per frame, as floornav's cell-driven lattice lookup does.
void BM_IntegrateFrameLutPeer(benchmark::State& state) {
  const auto cam = BenchCamera();
  const cv::Mat mask = BenchMask(cam);
  FrameIntegratorOptions options;
  options.max_range_m = 4.0;
  const internal::LutIntegratorPeer peer(cam, options, 0.05);
  VoteGrid grid;
  double yaw = 0;
  for (auto _ : state) {
    yaw += 0.01;
    peer.Integrate(mask, Pose2{1.0, 2.0, yaw}, grid);
    benchmark::ClobberMemory();
  }
  state.SetLabel("per-pixel walk with a precomputed pixel-to-floor table, cells voted once");
}
BENCHMARK(BM_IntegrateFrameLutPeer)
    ->Name("IntegrateFrame.peer_pixel_lut")
    ->Unit(benchmark::kMicrosecond);

OccupancyGrid BigMap() {
  OccupancyGrid grid(GridGeometry{2000, 2000, 0.05, {-50, -50}});
  auto& cells = grid.mutable_cells();
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const std::size_t x = i % 2000, y = i / 2000;
    cells[i] = (x % 97 == 0 || y % 89 == 0)     ? CellState::kOccupied
               : ((x / 300 + y / 300) % 3 == 0) ? CellState::kUnknown
                                                : CellState::kFree;
  }
  return grid;
}

cv::Mat BigMapImage(const OccupancyGrid& grid) {
  cv::Mat image(grid.height(), grid.width(), CV_8UC1);
  for (int y = 0; y < grid.height(); ++y) {
    for (int x = 0; x < grid.width(); ++x) {
      const CellState s = grid.at(x, y);
      image.at<std::uint8_t>(grid.height() - 1 - y, x) = s == CellState::kOccupied ? 0
                                                         : s == CellState::kFree   ? 254
                                                                                   : 205;
    }
  }
  return image;
}

void BM_SaveRosMap(benchmark::State& state) {
  const OccupancyGrid grid = BigMap();
  floornav::testing::TempDir dir;
  for (auto _ : state) {
    auto ok = SaveRosMap(grid, dir.File("big.yaml"));
    if (!ok) state.SkipWithError(ok.error().message.c_str());
  }
  state.SetLabel("100 m x 100 m, 5 cm");
}
BENCHMARK(BM_SaveRosMap)->Name("SaveRosMap100m")->Unit(benchmark::kMillisecond);

void BM_SaveRosMapOpenCv(benchmark::State& state) {
  const cv::Mat image = BigMapImage(BigMap());
  floornav::testing::TempDir dir;
  for (auto _ : state) {
    benchmark::DoNotOptimize(cv::imwrite(dir.File("big.pgm"), image));
  }
  state.SetLabel("cv::imwrite of the PGM (not atomic)");
}
BENCHMARK(BM_SaveRosMapOpenCv)->Name("SaveRosMap100m.peer")->Unit(benchmark::kMillisecond);

void BM_LoadRosMap(benchmark::State& state) {
  floornav::testing::TempDir dir;
  if (!SaveRosMap(BigMap(), dir.File("big.yaml"))) state.SkipWithError("save failed");
  for (auto _ : state) {
    auto grid = LoadRosMap(dir.File("big.yaml"));
    if (!grid) state.SkipWithError(grid.error().message.c_str());
    benchmark::DoNotOptimize(grid);
  }
  state.SetLabel("100 m x 100 m, 5 cm");
}
BENCHMARK(BM_LoadRosMap)->Name("LoadRosMap100m")->Unit(benchmark::kMillisecond);

void BM_LoadRosMapOpenCv(benchmark::State& state) {
  floornav::testing::TempDir dir;
  cv::imwrite(dir.File("big.pgm"), BigMapImage(BigMap()));
  for (auto _ : state) {
    cv::Mat image = cv::imread(dir.File("big.pgm"), cv::IMREAD_UNCHANGED);
    benchmark::DoNotOptimize(image.data);
  }
  state.SetLabel("cv::imread of the PGM (no YAML, no classification)");
}
BENCHMARK(BM_LoadRosMapOpenCv)->Name("LoadRosMap100m.peer")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace floornav::mapping
