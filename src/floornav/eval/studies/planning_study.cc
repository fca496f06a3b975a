#include "floornav/eval/studies/planning_study.h"

#include <fmt/format.h>

#include <algorithm>

#include "floornav/planning/moving_ai.h"
#include "floornav/planning/planner.h"

namespace floornav::eval::studies {
namespace {

struct Tally {
  int queries = 0;
  int solved = 0;
  int measured = 0;  // reachable queries solved: the ones with an excess
  double excess_sum = 0.0;
  double excess_max = 0.0;

  void Add(const Tally& o) {
    queries += o.queries;
    solved += o.solved;
    measured += o.measured;
    excess_sum += o.excess_sum;
    excess_max = std::max(excess_max, o.excess_max);
  }
};

void Emit(const std::string& conditions, const Tally& t, std::vector<Measurement>& out) {
  out.push_back({"planning", "mean relative excess", conditions,
                 t.measured > 0 ? t.excess_sum / t.measured : 0.0, t.measured});
  out.push_back({"planning", "max relative excess", conditions, t.excess_max, t.measured});
  out.push_back({"planning", "queries solved", conditions,
                 t.queries > 0 ? static_cast<double>(t.solved) / t.queries : 0.0, t.queries});
}

Expected<Tally> RunMap(const PlanningStudyInputs& in, const std::string& name) {
  const std::string root = in.data_dir + "/planning/";
  auto grid = planning::LoadMovingAiMap(root + "maps/" + name + ".map");
  if (!grid) return tl::unexpected(grid.error());
  auto queries = planning::LoadMovingAiScenarios(root + "anyangle/" + name + ".map.scen");
  if (!queries) return tl::unexpected(queries.error());
  planning::PlannerOptions options;
  options.exact = true;
  // ALT landmarks only speed up the search (the lengths are the same); worth their set-up cost
  // when many queries run on one map.
  if (in.queries_per_map == 0 && (name.starts_with("mazes/") || name.starts_with("rooms/"))) {
    options.landmarks = 16;
  }
  planning::VisibilityPlanner planner(options);
  if (auto ok = planner.SetMap(*grid); !ok) return tl::unexpected(ok.error());
  const std::size_t n = queries->size();
  const std::size_t step =
      in.queries_per_map > 0 ? std::max<std::size_t>(1, n / in.queries_per_map) : 1;
  const int h = grid->height();
  Tally t;
  for (std::size_t i = step - 1; i < n; i += step) {
    const auto& q = (*queries)[i];
    auto r = planner.Plan(planning::MovingAiCornerToMap(q.start_x, q.start_y, h),
                          planning::MovingAiCornerToMap(q.goal_x, q.goal_y, h));
    ++t.queries;
    if (q.reference_length < 0) {
      t.solved += !r && r.error().code == ErrorCode::kNoPath;
      continue;
    }
    if (!r) continue;
    ++t.solved;
    ++t.measured;
    const double excess =
        q.reference_length > 0 ? r->path.length_m / q.reference_length - 1.0 : 0.0;
    t.excess_sum += excess;
    t.excess_max = std::max(t.excess_max, excess);
  }
  return t;
}

}  // namespace

Expected<std::vector<Measurement>> RunPlanningStudy(const PlanningStudyInputs& in,
                                                    const ProgressFn& progress) {
  std::vector<Measurement> out;
  Tally all;
  for (const auto& name : in.maps) {
    if (progress) progress("planning: " + name);
    auto t = RunMap(in, name);
    if (!t) return tl::unexpected(Annotate(t.error(), name));
    Emit(name, *t, out);
    all.Add(*t);
  }
  Emit("all maps", all, out);
  return out;
}

}  // namespace floornav::eval::studies
