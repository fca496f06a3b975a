// Planning benchmarks: the Willow Garage office (0.05 m, 0.45 m robot) and the Moving AI maps
// (exact mode) against an 8-connected grid A* measured in the same run.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <cmath>
#include <map>
#include <random>

#include "floornav/core/testing/test_support.h"
#include "floornav/mapping/map_io.h"
#include "floornav/planning/grid_astar.h"
#include "floornav/planning/internal/cspace.h"
#include "floornav/planning/moving_ai.h"
#include "floornav/planning/planner.h"

namespace floornav::planning {
namespace {

const mapping::OccupancyGrid* Willow() {
  static const auto grid = [] {
    auto g = mapping::LoadRosMap(
        floornav::testing::DataPath("maps/willow_garage/willow-full-0.05.yaml").string());
    return g ? std::optional<mapping::OccupancyGrid>(std::move(*g)) : std::nullopt;
  }();
  return grid ? &*grid : nullptr;
}

int g_subcells = 2;  // set per registered case below
PlannerOptions WillowOptions() {
  PlannerOptions o;
  o.robot_width_m = 0.45;
  o.cspace_subcells = g_subcells;
  return o;
}

// Free corridor points far apart in the office (map frame), fixed.
constexpr Point2 kWillowStart{10.0, 10.0};
constexpr Point2 kWillowGoal{40.0, 30.0};

void BM_WillowBuildAndQuery(benchmark::State& state) {
  const auto* grid = Willow();
  if (!grid) return state.SkipWithError("willow map missing");
  PlanStats stats;
  for (auto _ : state) {
    VisibilityPlanner planner(WillowOptions());
    if (!planner.SetMap(*grid)) return state.SkipWithError("SetMap failed");
    auto r = planner.Plan(kWillowStart, kWillowGoal);
    if (!r) return state.SkipWithError(r.error().message.c_str());
    benchmark::DoNotOptimize(r->path.length_m);
    stats = r->stats;
  }
  state.SetLabel(fmt::format(
      "1165x945 cells, 0.45 m robot, C-space cell 1/{} map cell; {} corners, {} expanded, "
      "{} sector sweeps",
      g_subcells, stats.graph_nodes, stats.expanded_nodes, stats.nodes_scanned));
}

// The C-space alone: separable disk growth (ours) against dilation + cv::distanceTransform.
void CSpaceCase(benchmark::State& state, bool reference) {
  const auto* grid = Willow();
  if (!grid) return state.SkipWithError("willow map missing");
  internal::CSpaceParams p;
  p.subcells = g_subcells;
  p.grow_cells = 0.225 / (grid->resolution_m() / g_subcells);
  p.smoothing_passes = static_cast<int>(std::lround(0.05 / (grid->resolution_m() / g_subcells)));
  const cv::Rect full(0, 0, grid->width() * g_subcells, grid->height() * g_subcells);
  cv::Mat blocked = cv::Mat::zeros(full.height, full.width, CV_8UC1);
  for (auto _ : state) {
    if (reference) {
      internal::ComputeCSpaceReference(*grid, p, full, blocked);
    } else {
      internal::ComputeCSpace(*grid, p, full, blocked);
    }
    benchmark::DoNotOptimize(blocked.data);
  }
  state.SetLabel(reference ? "dilate + cv::distanceTransform (precise) + smoothing"
                           : "separable disk growth + vectorised smoothing");
}
void BM_WillowCSpace(benchmark::State& state) { CSpaceCase(state, false); }
void BM_WillowCSpaceOpenCv(benchmark::State& state) { CSpaceCase(state, true); }

// Build (SetMap with the default lazy links) on the lower-left part of Willow covering the
// given fraction of its area, to show how the build grows with the map size.
void BM_WillowBuildBySize(benchmark::State& state) {
  const auto* grid = Willow();
  if (!grid) return state.SkipWithError("willow map missing");
  const double fraction = static_cast<double>(state.range(0)) / 100.0;
  auto geo = grid->geometry();
  geo.width = static_cast<int>(std::lround(grid->width() * std::sqrt(fraction)));
  geo.height = static_cast<int>(std::lround(grid->height() * std::sqrt(fraction)));
  mapping::OccupancyGrid part(geo);
  for (int y = 0; y < geo.height; ++y) {
    for (int x = 0; x < geo.width; ++x) part.set(x, y, grid->at(x, y));
  }
  std::int64_t nodes = 0;
  for (auto _ : state) {
    VisibilityPlanner planner(WillowOptions());
    if (!planner.SetMap(part)) return state.SkipWithError("SetMap failed");
    nodes = planner.Stats().graph_nodes;
  }
  state.SetLabel(fmt::format("{}x{} map cells ({:.1f} M C-space cells), {} corners", geo.width,
                             geo.height, 1e-6 * geo.width * geo.height * g_subcells * g_subcells,
                             nodes));
}

void BM_WillowBuildOnly(benchmark::State& state) {
  const auto* grid = Willow();
  if (!grid) return state.SkipWithError("willow map missing");
  for (auto _ : state) {
    VisibilityPlanner planner(WillowOptions());
    if (!planner.SetMap(*grid)) return state.SkipWithError("SetMap failed");
    benchmark::DoNotOptimize(planner.Stats().graph_nodes);
  }
}

std::vector<std::pair<Point2, Point2>> WillowQueries(const VisibilityPlanner& planner, int n) {
  std::mt19937 rng(3);
  const auto& geo = planner.CSpace().geometry;
  std::uniform_real_distribution<double> ux(geo.origin.x, geo.origin.x + geo.width_m());
  std::uniform_real_distribution<double> uy(geo.origin.y, geo.origin.y + geo.height_m());
  std::vector<std::pair<Point2, Point2>> out;
  while (static_cast<int>(out.size()) < n) {
    const Point2 a{ux(rng), uy(rng)}, b{ux(rng), uy(rng)};
    auto r = planner.Plan(a, b);  // also warms the link cache
    if (r && !r->start_escaped && Distance(a, b) > 10.0) out.emplace_back(a, b);
  }
  return out;
}

void BM_WillowQueryOnBuiltGraph(benchmark::State& state) {
  const auto* grid = Willow();
  if (!grid) return state.SkipWithError("willow map missing");
  VisibilityPlanner planner(WillowOptions());
  if (!planner.SetMap(*grid)) return state.SkipWithError("SetMap failed");
  const auto queries = WillowQueries(planner, 32);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& [a, b] = queries[i++ % queries.size()];
    auto r = planner.Plan(a, b);
    benchmark::DoNotOptimize(r);
  }
  state.SetLabel(
      fmt::format("32 random queries > 10 m apart, {} corners", planner.Stats().graph_nodes));
}

void BM_WillowGridAStar(benchmark::State& state) {
  const auto* grid = Willow();
  if (!grid) return state.SkipWithError("willow map missing");
  VisibilityPlanner planner(WillowOptions());
  if (!planner.SetMap(*grid)) return state.SkipWithError("SetMap failed");
  const auto queries = WillowQueries(planner, 32);
  GridAStarSolver solver(planner.CSpace().blocked);
  const auto& geo = planner.CSpace().geometry;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& [a, b] = queries[i++ % queries.size()];
    auto r = solver.Solve(geo.CellAt(a), geo.CellAt(b));
    benchmark::DoNotOptimize(r);
  }
  state.SetLabel("8-connected A* on the same C-space");
}

// A local change: a 0.4 m box appears and disappears in a corridor, with a warm link cache.
void BM_WillowIncrementalUpdate(benchmark::State& state) {
  const auto* grid = Willow();
  if (!grid) return state.SkipWithError("willow map missing");
  VisibilityPlanner planner(WillowOptions());
  if (!planner.SetMap(*grid)) return state.SkipWithError("SetMap failed");
  const auto queries = WillowQueries(planner, 16);
  mapping::OccupancyGrid changed = *grid;
  const auto c = grid->geometry().CellAt(kWillowStart);
  for (int y = c.y + 20; y < c.y + 28; ++y) {
    for (int x = c.x; x < c.x + 8; ++x) changed.set(x, y, mapping::CellState::kOccupied);
  }
  bool flip = false;
  for (auto _ : state) {
    flip = !flip;
    if (!planner.UpdateMap(flip ? changed : *grid)) return state.SkipWithError("update failed");
  }
  state.SetLabel(fmt::format("0.4 m box toggled; {} links cached", planner.Stats().graph_links));
}

void BM_WillowRebuild(benchmark::State& state) {
  const auto* grid = Willow();
  if (!grid) return state.SkipWithError("willow map missing");
  VisibilityPlanner planner(WillowOptions());
  mapping::OccupancyGrid changed = *grid;
  const auto c = grid->geometry().CellAt(kWillowStart);
  for (int y = c.y + 20; y < c.y + 28; ++y) {
    for (int x = c.x; x < c.x + 8; ++x) changed.set(x, y, mapping::CellState::kOccupied);
  }
  bool flip = false;
  for (auto _ : state) {
    flip = !flip;
    if (!planner.SetMap(flip ? changed : *grid)) return state.SkipWithError("SetMap failed");
  }
  state.SetLabel("full SetMap of the changed map");
}

// Moving AI: mean query time over the scenario (exact mode, warm graph) vs grid A*.
struct MovingAiCase {
  mapping::OccupancyGrid grid;
  std::vector<ScenarioQuery> anyangle;
};

const MovingAiCase* LoadCase(const std::string& name) {
  static std::map<std::string, std::optional<MovingAiCase>> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    std::optional<MovingAiCase> c;
    auto g = LoadMovingAiMap(floornav::testing::DataPath("planning/maps/" + name + ".map"));
    auto q = LoadMovingAiScenarios(
        floornav::testing::DataPath("planning/anyangle/" + name + ".map.scen"));
    if (g && q) {
      c = MovingAiCase{std::move(*g), {}};
      // Every 8th query (all buckets), reachable ones only.
      for (std::size_t i = 0; i < q->size(); i += 8) {
        if ((*q)[i].reference_length > 0) c->anyangle.push_back((*q)[i]);
      }
    }
    it = cache.emplace(name, std::move(c)).first;
  }
  return it->second ? &*it->second : nullptr;
}

void BM_MovingAiVisibility(benchmark::State& state, const std::string& name) {
  const MovingAiCase* c = LoadCase(name);
  if (!c) return state.SkipWithError("benchmark data missing");
  PlannerOptions o;
  o.exact = true;
  VisibilityPlanner planner(o);
  if (!planner.SetMap(c->grid)) return state.SkipWithError("SetMap failed");
  const int h = c->grid.height();
  double worst = 0.0;
  for (const auto& q : c->anyangle) {  // warm the lazy links, check the lengths
    auto r = planner.Plan(MovingAiCornerToMap(q.start_x, q.start_y, h),
                          MovingAiCornerToMap(q.goal_x, q.goal_y, h));
    if (r) worst = std::max(worst, std::abs(r->path.length_m / q.reference_length - 1));
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& q = c->anyangle[i++ % c->anyangle.size()];
    auto r = planner.Plan(MovingAiCornerToMap(q.start_x, q.start_y, h),
                          MovingAiCornerToMap(q.goal_x, q.goal_y, h));
    benchmark::DoNotOptimize(r);
  }
  state.SetLabel(fmt::format("{} queries, {} corners, max |len/optimal-1| {:.1e}",
                             c->anyangle.size(), planner.Stats().graph_nodes, worst));
}

void BM_MovingAiGrid(benchmark::State& state, const std::string& name) {
  const MovingAiCase* c = LoadCase(name);
  if (!c) return state.SkipWithError("benchmark data missing");
  const int w = c->grid.width(), h = c->grid.height();
  cv::Mat blocked(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      blocked.at<std::uint8_t>(y, x) = c->grid.at(x, y) != mapping::CellState::kFree;
    }
  }
  GridAStarSolver solver(blocked);
  // File cell (x, y) = grid cell (x, h - 1 - y); lengths between cell centres.
  double ratio_sum = 0.0;
  int n = 0;
  for (const auto& q : c->anyangle) {
    auto r = solver.Solve({q.start_x, h - 1 - q.start_y}, {q.goal_x, h - 1 - q.goal_y});
    if (r && q.reference_length > 0) {
      ratio_sum += r->length_cells / q.reference_length;
      ++n;
    }
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& q = c->anyangle[i++ % c->anyangle.size()];
    auto r = solver.Solve({q.start_x, h - 1 - q.start_y}, {q.goal_x, h - 1 - q.goal_y});
    benchmark::DoNotOptimize(r);
  }
  state.SetLabel(fmt::format("8-connected A*, mean length / any-angle optimum {:.4f}",
                             n ? ratio_sum / n : 0.0));
}

void BM_BuildTime(benchmark::State& state, const std::string& name) {
  const MovingAiCase* c = LoadCase(name);
  if (!c) return state.SkipWithError("benchmark data missing");
  PlannerOptions o;
  o.exact = true;
  o.precompute_graph = true;
  std::int64_t links = 0, nodes = 0;
  for (auto _ : state) {
    VisibilityPlanner planner(o);
    if (!planner.SetMap(c->grid)) return state.SkipWithError("SetMap failed");
    links = planner.Stats().graph_links;
    nodes = planner.Stats().graph_nodes;
  }
  state.SetLabel(fmt::format("{}x{} cells, {} corners, {} links (full graph)", c->grid.width(),
                             c->grid.height(), nodes, links));
}

const char* const kMaps[] = {"dao/arena",         "dao/den520d",       "dao/brc202d",
                             "da2/ht_chantry",    "rooms/8room_000",   "rooms/32room_000",
                             "mazes/maze512-1-0", "mazes/maze512-16-0"};

void WithSubcells(benchmark::State& state, void (*fn)(benchmark::State&), int k) {
  g_subcells = k;
  fn(state);
}

const bool kWillowRegistered = [] {
  const std::pair<const char*, void (*)(benchmark::State&)> cases[] = {
      {"build+query", BM_WillowBuildAndQuery}, {"build", BM_WillowBuildOnly},
      {"query", BM_WillowQueryOnBuiltGraph},   {"query.peer", BM_WillowGridAStar},
      {"update", BM_WillowIncrementalUpdate},  {"update.peer", BM_WillowRebuild}};
  benchmark::RegisterBenchmark("willow/cspace", WithSubcells, BM_WillowCSpace, 2)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("willow/cspace.peer", WithSubcells, BM_WillowCSpaceOpenCv, 2)
      ->Unit(benchmark::kMillisecond);
  for (int percent : {6, 25, 50, 100}) {
    benchmark::RegisterBenchmark(("willow-size/build/" + std::to_string(percent) + "%").c_str(),
                                 WithSubcells, BM_WillowBuildBySize, 2)
        ->Arg(percent)
        ->Unit(benchmark::kMillisecond);
  }
  for (int k : {2, 1}) {
    const std::string prefix = k == 2 ? "willow/" : "willow-coarse/";
    for (const auto& [name, fn] : cases) {
      const bool fast = std::string(name).find("query") != std::string::npos &&
                        std::string(name).find("build") == std::string::npos;
      benchmark::RegisterBenchmark((prefix + name).c_str(), WithSubcells, fn, k)
          ->Unit(fast ? benchmark::kMicrosecond : benchmark::kMillisecond);
    }
  }
  return true;
}();

const bool kRegistered = [] {
  for (const char* m : kMaps) {
    const std::string name = m;
    benchmark::RegisterBenchmark(("movingai/" + name + "/query").c_str(), BM_MovingAiVisibility,
                                 name)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("movingai/" + name + "/query.peer").c_str(), BM_MovingAiGrid,
                                 name)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("build/" + name).c_str(), BM_BuildTime, name)
        ->Unit(benchmark::kMillisecond);
  }
  return true;
}();

}  // namespace
}  // namespace floornav::planning
