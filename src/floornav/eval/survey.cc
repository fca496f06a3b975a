#include "floornav/eval/survey.h"

#include <fmt/format.h>

namespace floornav::eval {

std::optional<Point2> NextSurveyTarget(const mapping::OccupancyGrid& map, Point2 centre,
                                       Point2 robot, double survey_radius_m,
                                       const std::vector<Point2>& visited, int min_cells) {
  using mapping::CellState;
  const auto& g = map.geometry();
  const auto state = [&](int x, int y) {
    return g.Contains({x, y}) ? map.at(x, y) : CellState::kUnknown;
  };
  const auto line_of_sight = [&](Point2 a, Point2 b) {
    const double d = Distance(a, b);
    const double step = g.resolution_m;
    for (double t = step; t < d - step; t += step)
      if (map.StateAt(a + (b - a) * (t / d)) == CellState::kOccupied) return false;
    return true;
  };
  std::vector<Point2> frontier;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      if (map.at(x, y) != CellState::kFree) continue;
      const Point2 p = g.CellCenter({x, y});
      if (Distance(p, centre) > survey_radius_m) continue;
      if (state(x + 1, y) != CellState::kUnknown && state(x - 1, y) != CellState::kUnknown &&
          state(x, y + 1) != CellState::kUnknown && state(x, y - 1) != CellState::kUnknown)
        continue;
      bool done = false;
      for (Point2 v : visited) done = done || Distance(v, p) < 1.5;
      if (!done && line_of_sight(centre, p)) frontier.push_back(p);
    }
  std::optional<Point2> best;
  double best_score = -1e9;
  for (Point2 f : frontier) {
    int cells = 0;
    for (Point2 q : frontier) cells += Distance(f, q) < 1.0;
    if (cells < min_cells) continue;
    const double score = cells - 3.0 * Distance(f, robot);
    if (score > best_score) {
      best_score = score;
      best = f;
    }
  }
  return best;
}

int SurveyRoom(Rig& r, double survey_s, const GroundTruth& truth, PhaseProgress progress,
               PhaseReport& report) {
  sim::Simulator& sim = r.sim();
  const PhaseStart begin = PhaseStart::Begin(r, "survey", report);
  const double t0 = begin.time_s;
  const Point2 centre = r.nav().State().T_map_base.translation();
  const auto left = [&] { return survey_s - (sim.TimeS() - t0); };
  const auto cycle = [&] {
    r.Cycle("survey");
    if (progress.progress && ++*progress.done % 10 == 0)
      progress.progress->Update(*progress.done, "survey: " + r.nav().State().status_text);
  };
  std::vector<Point2> visited;
  while (left() > 3.0) {
    const Point2 robot = r.nav().State().T_map_base.translation();
    const auto target = NextSurveyTarget(r.nav().MapSnapshot(), centre, robot, 5.0, visited, 12);
    if (!target) break;
    visited.push_back(*target);
    if (!r.nav().SetGoal(*target)) continue;
    const double start = sim.TimeS();
    while (left() > 0 && sim.TimeS() - start < 25.0 && !Finished(r.nav().State().mode) &&
           Distance(r.nav().State().T_map_base.translation(), *target) > 1.2)
      cycle();
    r.nav().Cancel();
  }
  r.nav().Cancel();
  for (int i = 0; i < 10; ++i) cycle();  // stop
  begin.Finish(r, truth, report);
  report.status = fmt::format("surveyed towards {} frontiers", visited.size());
  return static_cast<int>(visited.size());
}

}  // namespace floornav::eval
