// One localization of a 10 m x 10 m local map against the Willow Garage map (target <= 100 ms
// median), its peer (branch-and-bound correlative matching over the whole map and every
// heading, internal/correlative_peer.h), the correlative search against two peers on the same
// window and ranges, and the time against the number of local angles (window sizes). The inputs are
// in testing/bench_inputs.h; correlative_peer_test checks each peer finds floornav's result there.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "floornav/core/testing/test_support.h"
#include "floornav/localization/internal/correlative.h"
#include "floornav/localization/internal/correlative_peer.h"
#include "floornav/localization/internal/likelihood_field.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/localization/testing/bench_inputs.h"
#include "floornav/mapping/map_io.h"

namespace floornav::localization {
namespace {

const Pose2 kTruth = testing::kBenchTruth;

struct Fixture {
  mapping::OccupancyGrid global;
  std::unique_ptr<MapMatcher> matcher;
  std::unique_ptr<internal::MapCorrelativePeer> peer;
};

Fixture* GetFixture() {
  static Fixture* fixture = [] {
    auto* f = new Fixture;
    auto map = mapping::LoadRosMap(::floornav::testing::DataPath(testing::kBenchMap).string());
    if (!map) return f;
    f->global = std::move(*map);
    f->matcher = std::make_unique<MapMatcher>(f->global, LocalizerOptions{});
    f->matcher->Precompute();  // cached per global map, outside the timings
    f->peer = std::make_unique<internal::MapCorrelativePeer>(f->global);  // likewise
    return f;
  }();
  return fixture;
}

mapping::OccupancyGrid LocalMap(const Fixture& f, double size_m) {
  return testing::BenchLocalMap(f.global, size_m);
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

// Peer: branch-and-bound correlative matching (max-pooled levels of 0.2 to 6.4 m) of the
// window's wall points over every 0.1 m cell of the map and every 2 degrees, its score grids
// built outside the timing.
void BM_LocalizeWillow10mPeer(benchmark::State& state) {
  Fixture* f = GetFixture();
  if (!f->matcher) {
    state.SkipWithError("Willow Garage map not found");
    return;
  }
  const auto local = LocalMap(*f, 10.0);
  double err = 0;
  for (auto _ : state) {
    const Pose2 pose = f->peer->Match(local);
    benchmark::DoNotOptimize(pose);
    err = Distance(pose.translation(), kTruth.translation());
  }
  state.counters["error_cm"] = 100 * err;
  state.SetLabel("branch-and-bound correlative matching, whole map, 0.1 m x 2 degrees");
}
BENCHMARK(BM_LocalizeWillow10mPeer)
    ->Name("localize_willow_10m.peer_bnb_correlative")
    ->Unit(benchmark::kMillisecond);

// The paper profile alone on the same 10 m window.
void BM_LocalizeWillow10mPaper(benchmark::State& state) {
  Fixture* f = GetFixture();
  if (!f->matcher) {
    state.SkipWithError("Willow Garage map not found");
    return;
  }
  const MapMatcher matcher(f->global, PaperProfile());
  const auto local = LocalMap(*f, 10.0);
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
BENCHMARK(BM_LocalizeWillow10mPaper)
    ->Name("localize_willow_10m_paper")
    ->Unit(benchmark::kMillisecond);

// floornav's branch-and-bound correlative search (testing::MakeBenchSearch: a 6 m window, every
// 0.1 m cell within 3 m of the truth, every 2 degrees within 30 degrees) against two peers on
// the same grids and ranges: the two-level search and an exhaustive scan. All return the best
// score; the grids are built outside the timing.
testing::BenchSearch* GetSearchSetup() {
  static testing::BenchSearch* setup = [] {
    auto* s = new testing::BenchSearch;
    Fixture* f = GetFixture();
    if (f->matcher) *s = testing::MakeBenchSearch(f->global);
    return s;
  }();
  return setup;
}

void BM_BranchAndBoundSearch6m(benchmark::State& state) {
  testing::BenchSearch* s = GetSearchSetup();
  if (s->query.wall_points.empty()) {
    state.SkipWithError("Willow Garage map not found");
    return;
  }
  internal::CorrelativePose best;
  for (auto _ : state) {
    const auto poses =
        internal::SearchCorrelative(s->grids.walls, s->grids.free, s->grids.geometry, s->query);
    if (!poses.empty()) best = poses.front();
    benchmark::DoNotOptimize(best);
  }
  state.counters["score"] = best.score;
  state.SetLabel("branch and bound, 7 max-pooled levels, best 2 distinct poses");
}
BENCHMARK(BM_BranchAndBoundSearch6m)->Name("correlative_search_6m")->Unit(benchmark::kMillisecond);

void BM_TwoLevelSearch6m(benchmark::State& state) {
  testing::BenchSearch* s = GetSearchSetup();
  if (s->query.wall_points.empty()) {
    state.SkipWithError("Willow Garage map not found");
    return;
  }
  const internal::MaxPooledCorrelativeSearch search(testing::WallScores(s->grids),
                                                    s->grids.geometry.resolution_m, {8});
  const internal::PeerQuery query = testing::PeerQueryOf(s->query);
  internal::PeerBest best;
  for (auto _ : state) {
    best = search.Search(query);
    benchmark::DoNotOptimize(best);
  }
  state.counters["score"] = best.score;
  state.SetLabel("two-level correlative search, 0.8 m blocks");
}
BENCHMARK(BM_TwoLevelSearch6m)
    ->Name("correlative_search_6m.peer_two_level")
    ->Unit(benchmark::kMillisecond);

void BM_ExhaustiveSearch6m(benchmark::State& state) {
  testing::BenchSearch* s = GetSearchSetup();
  if (s->query.wall_points.empty()) {
    state.SkipWithError("Willow Garage map not found");
    return;
  }
  const auto& g = s->grids.geometry;
  int best = 0;
  for (auto _ : state) {
    best = std::numeric_limits<int>::min();
    for (double yaw : s->query.yaws) {
      const double c = std::cos(yaw), sn = std::sin(yaw);
      std::vector<int> ox, oy;
      for (Point2 p : s->query.wall_points) {
        ox.push_back(static_cast<int>(std::lround((c * p.x - sn * p.y) / g.resolution_m)));
        oy.push_back(static_cast<int>(std::lround((sn * p.x + c * p.y) / g.resolution_m)));
      }
      for (int ty = s->query.y0; ty <= s->query.y1; ++ty) {
        for (int tx = s->query.x0; tx <= s->query.x1; ++tx) {
          int sum = 0;
          for (std::size_t i = 0; i < ox.size(); ++i)
            sum += s->grids.walls.at(0, tx + ox[i], ty + oy[i]);
          best = std::max(best, sum);
        }
      }
    }
    benchmark::DoNotOptimize(best);
  }
  state.counters["score"] = best;
  state.SetLabel("exhaustive scan of every pose");
}
BENCHMARK(BM_ExhaustiveSearch6m)
    ->Name("correlative_search_6m.peer_exhaustive")
    ->Unit(benchmark::kMillisecond);

// The likelihood profile's precomputation (distance field, search grids, wall directions) of a
// 100 m x 100 m map at 0.05 m: the Willow Garage map tiled.
void BM_FieldPrecompute100m(benchmark::State& state) {
  Fixture* f = GetFixture();
  if (!f->matcher) {
    state.SkipWithError("Willow Garage map not found");
    return;
  }
  mapping::GridGeometry g{2000, 2000, 0.05, {0, 0}};
  mapping::OccupancyGrid big(g);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x)
      big.set(x, y, f->global.at(x % f->global.width(), y % f->global.height()));
  for (auto _ : state) {
    const auto field = internal::BuildLikelihoodField(big);
    const auto grids = internal::BuildFieldSearchGrids(big, field, 0.1, 0.15, 0.5, 7);
    const auto dirs = internal::WallDirectionHistogram(big, 3.0);
    benchmark::DoNotOptimize(grids);
    benchmark::DoNotOptimize(dirs);
  }
}
BENCHMARK(BM_FieldPrecompute100m)->Name("field_precompute_100m")->Unit(benchmark::kMillisecond);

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
