// Planning exactness: floornav's planner in exact mode against the optimal any-angle lengths of
// the Moving AI benchmarks (planning/anyangle/<family>/<name>.map.scen): relative excess
// (length / optimum - 1) per map and over all maps, and the fraction of queries solved (a
// reachable query planned, an unreachable one reported as kNoPath).
#pragma once

#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/eval/studies/measurement.h"

namespace floornav::eval::studies {

struct PlanningStudyInputs {
  std::string data_dir;
  std::vector<std::string> maps;  // "family/name" under planning/maps/
  // Queries per map, spread evenly over the scenario file (whose buckets grow in length);
  // 0: every query.
  int queries_per_map = 0;
};

Expected<std::vector<Measurement>> RunPlanningStudy(const PlanningStudyInputs& inputs,
                                                    const ProgressFn& progress = {});

}  // namespace floornav::eval::studies
