#include <benchmark/benchmark.h>

#include <cmath>
#include <opencv2/core.hpp>

#include "floornav/sim/renderer.h"
#include "floornav/sim/simulator.h"
#include "floornav/sim/world.h"

namespace floornav::sim {
namespace {

// A flat world of n short walls scattered on a 40 m x 40 m floor, and the robot in its centre
// looking at them.
World FlatWalls(int n) {
  World w;
  w.name = "walls";
  w.bounds_min = {-20, -20};
  w.bounds_max = {20, 20};
  std::uint32_t s = 12345;
  auto rnd = [&] {
    s = s * 1664525u + 1013904223u;
    return (s >> 8) / 16777216.0;
  };
  for (int i = 0; i < n; ++i) {
    Point2 a{-19 + 38 * rnd(), -19 + 38 * rnd()};
    if (Norm(a) < 2.0) a = a * (2.0 / std::max(0.1, Norm(a)));
    const double ang = 2 * kPi * rnd();
    Wall wall;
    wall.points = {a, a + Point2{std::cos(ang), std::sin(ang)} * 0.8};
    wall.height_m = 1.0;
    w.walls.push_back(wall);
  }
  w.start = {0, 0, 0};
  return w;
}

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
BENCHMARK(BM_RenderOffice)->Name("render_office_768x512")->Unit(benchmark::kMillisecond);

void BM_RenderOfficeBrute(benchmark::State& state) {
  cv::setNumThreads(1);
  const Renderer r(MakeOfficeWorld(), SimCameraOptions{});
  double t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(r.RenderBruteForce({1.5, 7.5, 0.0}, t));
    t += 0.1;
  }
}
BENCHMARK(BM_RenderOfficeBrute)->Name("render_office_768x512.peer")->Unit(benchmark::kMillisecond);

void BM_RenderWalls(benchmark::State& state) {
  cv::setNumThreads(1);
  const Renderer r(FlatWalls(static_cast<int>(state.range(0))), SimCameraOptions{});
  for (auto _ : state) benchmark::DoNotOptimize(r.Render({0, 0, 0.3}, 0.0));
}
void BM_RenderWallsBrute(benchmark::State& state) {
  cv::setNumThreads(1);
  const Renderer r(FlatWalls(static_cast<int>(state.range(0))), SimCameraOptions{});
  for (auto _ : state) benchmark::DoNotOptimize(r.RenderBruteForce({0, 0, 0.3}, 0.0));
}
BENCHMARK(BM_RenderWalls)->Name("render_walls_10")->Arg(10)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderWallsBrute)
    ->Name("render_walls_10.peer")
    ->Arg(10)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderWalls)->Name("render_walls_100")->Arg(100)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderWallsBrute)
    ->Name("render_walls_100.peer")
    ->Arg(100)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderWalls)->Name("render_walls_1000")->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderWallsBrute)
    ->Name("render_walls_1000.peer")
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
