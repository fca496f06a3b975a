// Rendering and physics speed. Each render case has two peers, both the straightforward
// per-pixel renderer (every candidate primitive and every light for every pixel, no sorting or
// batching): ".peer_grid_index" takes its candidates from the uniform grid of primitives
// (the cells under each 16x16 tile's view wedge), ".peer_brute_force" tests every primitive.
// render_peers_test checks both render what Render() renders on these inputs.
#include <benchmark/benchmark.h>

#include <cmath>
#include <opencv2/core.hpp>

#include "floornav/sim/renderer.h"
#include "floornav/sim/simulator.h"
#include "floornav/sim/testing/bench_worlds.h"
#include "floornav/sim/world.h"

namespace floornav::sim {
namespace {

// Rendering is timed on one core: OpenCV's own threads (the optics blur) are switched off.
void BM_RenderOffice(benchmark::State& state) {
  cv::setNumThreads(1);
  const Renderer r(MakeOfficeWorld(), SimCameraOptions{});
  double t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(r.Render({1.5, 7.5, 0.0}, t));
    t += 0.1;
  }
}
void BM_RenderOfficeGrid(benchmark::State& state) {
  cv::setNumThreads(1);
  const Renderer r(MakeOfficeWorld(), SimCameraOptions{});
  double t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(r.RenderWithGridIndex({1.5, 7.5, 0.0}, t));
    t += 0.1;
  }
  state.SetLabel("per pixel, primitives from a uniform grid");
}
void BM_RenderOfficeBrute(benchmark::State& state) {
  cv::setNumThreads(1);
  const Renderer r(MakeOfficeWorld(), SimCameraOptions{});
  double t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(r.RenderBruteForce({1.5, 7.5, 0.0}, t));
    t += 0.1;
  }
  state.SetLabel("per pixel, every primitive");
}
BENCHMARK(BM_RenderOffice)->Name("render_office_768x512")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderOfficeGrid)
    ->Name("render_office_768x512.peer_grid_index")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderOfficeBrute)
    ->Name("render_office_768x512.peer_brute_force")
    ->Unit(benchmark::kMillisecond);

void BM_RenderWalls(benchmark::State& state) {
  cv::setNumThreads(1);
  const Renderer r(testing::FlatWalls(static_cast<int>(state.range(0))), SimCameraOptions{});
  for (auto _ : state) benchmark::DoNotOptimize(r.Render({0, 0, 0.3}, 0.0));
}
void BM_RenderWallsGrid(benchmark::State& state) {
  cv::setNumThreads(1);
  const Renderer r(testing::FlatWalls(static_cast<int>(state.range(0))), SimCameraOptions{});
  for (auto _ : state) benchmark::DoNotOptimize(r.RenderWithGridIndex({0, 0, 0.3}, 0.0));
  state.SetLabel("per pixel, primitives from a uniform grid");
}
void BM_RenderWallsBrute(benchmark::State& state) {
  cv::setNumThreads(1);
  const Renderer r(testing::FlatWalls(static_cast<int>(state.range(0))), SimCameraOptions{});
  for (auto _ : state) benchmark::DoNotOptimize(r.RenderBruteForce({0, 0, 0.3}, 0.0));
  state.SetLabel("per pixel, every primitive");
}
BENCHMARK(BM_RenderWalls)->Name("render_walls_10")->Arg(10)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderWallsGrid)
    ->Name("render_walls_10.peer_grid_index")
    ->Arg(10)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderWallsBrute)
    ->Name("render_walls_10.peer_brute_force")
    ->Arg(10)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderWalls)->Name("render_walls_100")->Arg(100)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderWallsGrid)
    ->Name("render_walls_100.peer_grid_index")
    ->Arg(100)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderWallsBrute)
    ->Name("render_walls_100.peer_brute_force")
    ->Arg(100)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderWalls)->Name("render_walls_1000")->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderWallsGrid)
    ->Name("render_walls_1000.peer_grid_index")
    ->Arg(1000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderWallsBrute)
    ->Name("render_walls_1000.peer_brute_force")
    ->Arg(1000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

// 60 s of simulated driving (physics, people, odometry; no rendering) at 10 Hz control.
void BM_Mission60s(benchmark::State& state) {
  const World office = MakeOfficeWorld();
  for (auto _ : state) {
    Simulator sim(office, SimulatorOptions{});
    WaypointDriveOptions drive;
    auto ok = DriveWaypoints(sim, {{18, 7.5}, {1.5, 7.5}, {18, 7.5}}, drive, [](Simulator& s) {
      benchmark::DoNotOptimize(s.ReadSonar());
      return s.TimeS() < 60.0;
    });
    benchmark::DoNotOptimize(ok);
  }
}
BENCHMARK(BM_Mission60s)->Name("mission_60s_physics")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace floornav::sim
