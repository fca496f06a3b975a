#include "floornav/eval/survey.h"

#include <fmt/format.h>

#include "floornav/nav/explorer.h"

namespace floornav::eval {

std::optional<Point2> NextSurveyTarget(const mapping::OccupancyGrid& map, Point2 centre,
                                       Point2 robot, double survey_radius_m,
                                       const std::vector<Point2>& visited, int min_cells) {
  nav::SurveyOptions survey;
  survey.radius_m = survey_radius_m;
  survey.min_cells = min_cells;
  nav::Explorer explorer{nav::ExploreOptions{}};
  for (Point2 v : visited) explorer.MarkVisited(v);
  return explorer.NextSurveyTarget(map, centre, robot, survey);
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
  const nav::SurveyOptions survey;
  nav::Explorer explorer{nav::ExploreOptions{}};
  while (left() > 3.0 && !r.StopRequested()) {
    const Point2 robot = r.nav().State().T_map_base.translation();
    const auto target = explorer.NextSurveyTarget(r.nav().MapSnapshot(), centre, robot, survey);
    if (!target) break;
    explorer.MarkVisited(*target);
    if (!r.nav().SetGoal(*target)) continue;
    const double start = sim.TimeS();
    while (left() > 0 && sim.TimeS() - start < 25.0 && !Finished(r.nav().State().mode) &&
           !r.StopRequested() && Distance(r.nav().State().T_map_base.translation(), *target) > 1.2)
      cycle();
    r.nav().Cancel();
  }
  r.nav().Cancel();
  for (int i = 0; i < 10; ++i) cycle();  // stop
  begin.Finish(r, truth, report);
  const std::size_t targets = explorer.visited().size();
  report.status = fmt::format("surveyed towards {} frontiers", targets);
  return static_cast<int>(targets);
}

}  // namespace floornav::eval
