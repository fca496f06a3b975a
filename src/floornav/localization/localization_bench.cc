// One localization of a 10 m x 10 m local map against the Willow Garage map (target <= 100 ms
// median), its peer (a brute-force correlation search over a coarse (x, y, yaw) grid), and the
// time against the number of local angles (window sizes).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "floornav/core/testing/test_support.h"
#include "floornav/localization/internal/correlative.h"
#include "floornav/localization/internal/likelihood_field.h"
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
    f->matcher->Precompute();  // cached per global map, outside the timings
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

// Branch-and-bound correlative search against an exhaustive scan of the same grids: a 6 m
// window's wall points (0.25 m apart), every 0.1 m cell within 3 m of the truth and every
// 2 degrees within 30 degrees of it. Both return the best pose; the exhaustive scan is the
// peer.
struct SearchSetup {
  internal::FieldSearchGrids grids;
  internal::CorrelativeQuery query;
  Point2 centre;
};
SearchSetup* GetSearchSetup() {
  static SearchSetup* setup = [] {
    auto* s = new SearchSetup;
    Fixture* f = GetFixture();
    if (!f->matcher) return s;
    const internal::LikelihoodField field = internal::BuildLikelihoodField(f->global);
    s->grids = internal::BuildFieldSearchGrids(f->global, field, 0.1, 0.15, 0.5, 7);
    const auto points = internal::SampleFieldPoints(LocalMap(*f, 6.0), 0.25, 0.2, 0.2);
    for (Point2 p : points.walls) s->centre += p;
    s->centre = s->centre / static_cast<double>(std::max<std::size_t>(1, points.walls.size()));
    for (Point2 p : points.walls) s->query.wall_points.push_back(p - s->centre);
    for (int d = -15; d <= 15; ++d) s->query.yaws.push_back(kTruth.yaw_rad + DegToRad(2.0 * d));
    const Point2 landed = kTruth * s->centre;
    const auto lo = s->grids.geometry.CellAt(landed - Point2{3, 3});
    const auto hi = s->grids.geometry.CellAt(landed + Point2{3, 3});
    s->query.x0 = lo.x;
    s->query.x1 = hi.x;
    s->query.y0 = lo.y;
    s->query.y1 = hi.y;
    s->query.keep = 2;
    return s;
  }();
  return setup;
}

void BM_BranchAndBoundSearch6m(benchmark::State& state) {
  SearchSetup* s = GetSearchSetup();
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
}
BENCHMARK(BM_BranchAndBoundSearch6m)
    ->Name("correlative_search_6m.branch_and_bound")
    ->Unit(benchmark::kMillisecond);

void BM_ExhaustiveSearch6m(benchmark::State& state) {
  SearchSetup* s = GetSearchSetup();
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
}
BENCHMARK(BM_ExhaustiveSearch6m)->Name("correlative_search_6m.peer")->Unit(benchmark::kMillisecond);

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
