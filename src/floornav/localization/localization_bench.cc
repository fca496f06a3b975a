// One localization of a 10 m x 10 m local map against the Willow Garage map (target <= 100 ms
// median), its peer (a brute-force correlation search over a coarse (x, y, yaw) grid), and the
// time against the number of local angles (window sizes).
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <random>

#include "floornav/core/testing/test_support.h"
#include "floornav/localization/internal/wall_mask.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/localization/testing/localization_testing.h"
#include "floornav/mapping/map_io.h"

namespace floornav::localization {
namespace {

const char* kWillow = "maps/willow_garage/willow-full-0.05.yaml";
const Pose2 kTruth{20.0, 22.0, 0.5};

struct Fixture {
  mapping::OccupancyGrid global;
  std::unique_ptr<MapMatcher> matcher;
  std::vector<std::uint8_t> wall_distance;  // for the peer
};

Fixture* GetFixture() {
  static Fixture* fixture = [] {
    auto* f = new Fixture;
    auto map = mapping::LoadRosMap(::floornav::testing::DataPath(kWillow).string());
    if (!map) return f;
    f->global = std::move(*map);
    f->matcher = std::make_unique<MapMatcher>(f->global, LocalizerOptions{});
    f->wall_distance = internal::ChamferDistance(
        internal::WallMask(f->global, internal::WallReachCells(0.1, f->global.resolution_m())),
        f->global.width(), f->global.height());
    return f;
  }();
  return fixture;
}

mapping::OccupancyGrid LocalMap(const Fixture& f, double size_m) {
  auto local = testing::CutWindow(f.global, kTruth, size_m);
  std::mt19937 rng(5);
  testing::Degrade(local, testing::Degradation{}, rng);
  return local;
}

void BM_LocalizeWillow10m(benchmark::State& state) {
  Fixture* f = GetFixture();
  if (!f->matcher) {
    state.SkipWithError("Willow Garage map not found");
    return;
  }
  const auto local = LocalMap(*f, 10.0);
  double err = 0;
  int angles = 0;
  int status = 0;
  for (auto _ : state) {
    auto r = f->matcher->Match(local);
    benchmark::DoNotOptimize(r);
    err = Distance(r->T_global_local.translation(), kTruth.translation());
    angles = r->local_angles;
    status = r->status;
  }
  state.counters["error_cm"] = 100 * err;
  state.counters["status"] = status;  // 0 localized, 1 ambiguous, 2 not localized
  state.counters["local_angles"] = angles;
  state.counters["global_angles"] = static_cast<double>(f->matcher->global_angles().size());
}
BENCHMARK(BM_LocalizeWillow10m)->Name("localize_willow_10m")->Unit(benchmark::kMillisecond);

// The correlative search (LocalizerOptions::correlative_*) on a 6 m window (a mission-sized
// local map: a turn in place sees about 3 m around) against the whole Willow Garage map, the
// worst case of its cost (it grows with the global map's known area). The grids are built on
// the first match, outside the timing.
void BM_LocalizeWillow6mCorrelative(benchmark::State& state) {
  Fixture* f = GetFixture();
  if (!f->matcher) {
    state.SkipWithError("Willow Garage map not found");
    return;
  }
  LocalizerOptions o;
  o.correlative_below_angles = 1000;
  o.correlative_max_wall_length_m = 1000;
  const MapMatcher matcher(f->global, o);
  const auto local = LocalMap(*f, 6.0);
  (void)matcher.Match(local);
  double err = 0;
  int status = 0;
  for (auto _ : state) {
    auto r = matcher.Match(local);
    benchmark::DoNotOptimize(r);
    err = Distance(r->T_global_local.translation(), kTruth.translation());
    status = r->status;
  }
  state.counters["error_cm"] = 100 * err;
  state.counters["status"] = status;
}
BENCHMARK(BM_LocalizeWillow6mCorrelative)
    ->Name("localize_willow_6m_correlative")
    ->Unit(benchmark::kMillisecond);

// Peer: score every pose of a 0.25 m x 0.25 m x 6 degree grid over the whole map by how many
// local wall points land on global walls, and keep the best.
void BM_LocalizeWillow10mPeer(benchmark::State& state) {
  Fixture* f = GetFixture();
  if (!f->matcher) {
    state.SkipWithError("Willow Garage map not found");
    return;
  }
  const auto local = LocalMap(*f, 10.0);
  // Local wall points: occupied cells, every other one.
  std::vector<Point2> points;
  const auto& lg = local.geometry();
  int k = 0;
  for (int y = 0; y < lg.height; ++y)
    for (int x = 0; x < lg.width; ++x)
      if (local.at(x, y) == mapping::CellState::kOccupied && (k++ % 2 == 0))
        points.push_back(lg.CellCenter({x, y}));
  const auto& gg = f->global.geometry();
  double err = 0;
  for (auto _ : state) {
    int best = -1;
    Pose2 best_pose;
    for (int it = 0; it < 60; ++it) {
      const double yaw = it * DegToRad(6.0) - kPi;
      const double c = std::cos(yaw), s = std::sin(yaw);
      std::vector<Point2> rotated(points.size());
      for (std::size_t i = 0; i < points.size(); ++i)
        rotated[i] = {c * points[i].x - s * points[i].y, s * points[i].x + c * points[i].y};
      for (double ty = gg.origin.y; ty < gg.origin.y + gg.height_m(); ty += 0.25) {
        for (double tx = gg.origin.x; tx < gg.origin.x + gg.width_m(); tx += 0.25) {
          int score = 0;
          for (Point2 p : rotated) {
            const int cx = static_cast<int>((p.x + tx - gg.origin.x) / gg.resolution_m);
            const int cy = static_cast<int>((p.y + ty - gg.origin.y) / gg.resolution_m);
            if (cx < 0 || cy < 0 || cx >= gg.width || cy >= gg.height) continue;
            score += f->wall_distance[static_cast<std::size_t>(cy) * gg.width + cx] <= 3;
          }
          if (score > best) {
            best = score;
            best_pose = {tx, ty, yaw};
          }
        }
      }
    }
    benchmark::DoNotOptimize(best_pose);
    err = Distance(best_pose.translation(), kTruth.translation());
  }
  state.counters["error_cm"] = 100 * err;
}
BENCHMARK(BM_LocalizeWillow10mPeer)
    ->Name("localize_willow_10m.peer")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// Time against the number of local angles: windows of 4 to 16 m.
void BM_MatchVsWindowSize(benchmark::State& state) {
  Fixture* f = GetFixture();
  if (!f->matcher) {
    state.SkipWithError("Willow Garage map not found");
    return;
  }
  const auto local = LocalMap(*f, static_cast<double>(state.range(0)));
  int angles = 0;
  long long hypotheses = 0;
  for (auto _ : state) {
    auto r = f->matcher->Match(local);
    benchmark::DoNotOptimize(r);
    angles = r->local_angles;
    hypotheses = r->hypotheses;
  }
  state.counters["local_angles"] = angles;
  state.counters["hypotheses"] = static_cast<double>(hypotheses);
}
BENCHMARK(BM_MatchVsWindowSize)
    ->Name("match_vs_window_m")
    ->Arg(4)
    ->Arg(6)
    ->Arg(8)
    ->Arg(10)
    ->Arg(12)
    ->Arg(16)
    ->Unit(benchmark::kMillisecond);

// Building the global matcher (done once per map).
void BM_PrecomputeWillow(benchmark::State& state) {
  Fixture* f = GetFixture();
  if (!f->matcher) {
    state.SkipWithError("Willow Garage map not found");
    return;
  }
  for (auto _ : state) {
    MapMatcher m(f->global, LocalizerOptions{});
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK(BM_PrecomputeWillow)->Name("precompute_willow")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace floornav::localization
