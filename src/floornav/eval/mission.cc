#include "floornav/eval/mission.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <tuple>

#include "floornav/core/progress.h"
#include "floornav/eval/camera_choice.h"
#include "floornav/eval/coverage.h"
#include "floornav/eval/ground_truth.h"
#include "floornav/eval/internal/report_json.h"
#include "floornav/eval/kidnap.h"
#include "floornav/eval/phase.h"
#include "floornav/eval/survey.h"
#include "floornav/mapping/map_io.h"
#include "floornav/sim/world.h"

namespace floornav::eval {

namespace {

// What every step of the mission works on.
struct Mission {
  const MissionOptions& options;
  const RunConfig& config;
  const GroundTruth& truth;
  Rig& rig;
  std::mt19937_64& rng;
  PhaseProgress progress;
  MissionRun& run;
  const MissionHooks& hooks;
  std::chrono::steady_clock::time_point wall0;
  double next_autosave_s = 0.0;                     // simulated time of the next autosave
  std::optional<mapping::OccupancyGrid> reference;  // MissionOptions::reference_map, loaded
};

// What the kidnapped robot relocalizes in, for the report's notes.
std::string_view KnownMapName(const Mission& m) {
  return m.reference ? "the given map" : "the built map";
}

// MissionOptions::reference_map, loaded (none when empty); errors name the flag and the file.
Expected<std::optional<mapping::OccupancyGrid>> LoadReferenceMap(const std::string& path) {
  if (path.empty()) return std::optional<mapping::OccupancyGrid>();
  auto map = mapping::LoadRosMap(path);
  if (!map) return tl::unexpected(Annotate(map.error(), "--map"));
  return std::optional<mapping::OccupancyGrid>(std::move(*map));
}

// The options with the goals given by name (goal_name, second_goal_name) looked up in the
// world; kUsage naming the world's goals when it has no such goal.
Expected<MissionOptions> ResolveNamedGoals(const MissionOptions& options, const sim::World& world) {
  MissionOptions named = options;
  for (auto [name, point, flag] :
       {std::tuple{&options.goal_name, &named.goal, "--goal"},
        std::tuple{&options.second_goal_name, &named.second_goal, "--second-goal"}}) {
    if (!*name) continue;
    const std::string& wanted = **name;  // lambdas cannot capture structured bindings in clang 14
    auto it = std::find_if(world.goals.begin(), world.goals.end(),
                           [&](const auto& g) { return g.name == wanted; });
    if (it == world.goals.end()) {
      std::string known;
      for (const auto& g : world.goals) known += (known.empty() ? "" : ", ") + g.name;
      return MakeError(ErrorCode::kUsage,
                       "{} {}: expected x,y in metres or one of the goals of {} ({})", flag, **name,
                       world.name, known.empty() ? "none" : known);
    }
    *point = it->position;
  }
  return named;
}

struct MissionGoals {
  std::optional<Point2> first;   // none when exploring
  std::optional<Point2> second;  // none: drawn at random after the kidnapping
};

// The goals: given, the world's, or (the first) a random reachable one; each checked against
// the truth (the first also for being reachable from the start).
Expected<MissionGoals> ChooseGoals(Mission& m, const MissionOptions& named, const sim::World& world,
                                   Point2 start) {
  const MissionOptions& options = m.options;
  MissionGoals goals{named.goal, named.second_goal};
  if (!goals.first && !options.explore && !world.goals.empty())
    goals.first = world.goals[0].position;
  if (!goals.second && world.goals.size() >= 2) goals.second = world.goals[1].position;
  if (!goals.first && !options.explore) {
    goals.first = m.truth.RandomReachable(m.rng, start, 4.0, 15.0);
    if (!goals.first)
      return MakeError(ErrorCode::kNoPath, "no reachable goal found in {}", world.name);
  }
  if (goals.first && !options.explore) {
    if (auto ok = m.truth.CheckGoal(*goals.first, "the goal", start); !ok)
      return tl::unexpected(ok.error());
  }
  if (goals.second && options.kidnap) {
    if (auto ok = m.truth.CheckGoal(*goals.second, "the second goal", std::nullopt); !ok)
      return tl::unexpected(ok.error());
  }
  return goals;
}

// The simulated seconds between two coverage samples of an exploration.
constexpr double kCoverageSampleS = 5.0;

// Phase 2 as an exploration: the coverage of the floor the robot can reach (half its width of
// clearance) sampled against the truth as it goes; a phase stopped by its time limit keeps
// the map (and says so), the robot stopped.
void Explore(Mission& m, PhaseReport& phase2) {
  sim::Simulator& sim = m.rig.sim();
  const ReachableFloor floor(m.truth, sim.TruePose().translation(), m.config.nav.robot_width_m / 2);
  ExplorationReport e;
  e.strategy = m.config.nav.explore.strategy;
  e.reachable_m2 = floor.area_m2();
  const double t0 = sim.TimeS(), d0 = sim.DistanceTravelledM();
  double next_sample = 0.0;
  const auto sample = [&](bool last) {
    const double t = sim.TimeS() - t0;
    if (!last && t + 1e-9 < next_sample) return;
    next_sample += kCoverageSampleS;
    const ExploredCoverage c = floor.Measure(m.rig.nav().Map().ToOccupancyGrid());
    e.series.push_back(
        {std::round(t * 10) / 10, sim.DistanceTravelledM() - d0, c.coverage, c.mapped_m2});
    if (!e.time_to_90_s && c.coverage >= 0.90) e.time_to_90_s = t;
    if (!e.time_to_95_s && c.coverage >= 0.95) e.time_to_95_s = t;
  };
  m.rig.nav().Explore();
  RunPhase(m.rig, "explore", m.options.phase_timeout_s, m.progress, phase2, m.truth,
           [&] { sample(false); });
  sample(true);
  const ExploredCoverage c = floor.Measure(m.rig.nav().Map().ToOccupancyGrid());
  e.mapped_m2 = c.mapped_m2;
  e.coverage = c.coverage;
  e.obstacle_precision = c.obstacle_precision;
  e.obstacle_precision_03 = c.obstacle_precision_03;
  e.obstacle_cells = c.obstacle_cells;
  e.time_s = phase2.time_s;
  e.distance_m = phase2.distance_m;
  if (c.mapped_m2 > 0) e.distance_per_m2 = phase2.distance_m / c.mapped_m2;
  e.timed_out = !Finished(m.rig.nav().State().mode) && !m.rig.StopRequested();
  if (e.timed_out) {
    m.rig.nav().Cancel();
    for (int i = 0; i < 10; ++i) m.rig.Cycle("explore");  // stop
    m.run.report.notes.push_back(fmt::format(
        "the exploration stopped at its time limit ({:.0f} s) with {:.1f}% of the reachable "
        "floor mapped; the map is kept",
        m.options.phase_timeout_s, 100.0 * e.coverage));
  }
  m.run.report.exploration = std::move(e);
}

// Phase 2: to the first goal (or exploring) from the known start.
PhaseReport GoToFirstGoal(Mission& m, const MissionGoals& goals) {
  m.rig.StartNavigatorOnTheTruth();
  if (m.reference) {
    m.rig.nav().SetReferenceMap(*m.reference);
    const auto& g = m.reference->geometry();
    m.run.report.notes.push_back(fmt::format(
        "the navigator had the map {} ({} x {} cells at {:.3f} m) as its reference from the start",
        m.options.reference_map, g.width, g.height, g.resolution_m));
  }
  PhaseReport phase2;
  if (m.options.explore) {
    Explore(m, phase2);
  } else {
    m.run.picture.goals.push_back(*goals.first);
    phase2.goal = goals.first;
    auto plan = m.rig.nav().SetGoal(*goals.first);
    if (plan) m.run.picture.paths.push_back(plan->path.waypoints);
    RunPhase(m.rig, "goto", m.options.phase_timeout_s, m.progress, phase2, m.truth);
  }
  m.run.report.phases.push_back(phase2);
  return phase2;
}

// One turn in place at the goal maps the room the robot stands in, the place it will be
// carried to.
void LookAround(Mission& m) {
  const double rate = m.config.nav.recovery.look_around_radps;
  const double t_turn = m.options.look_around_rad / rate;
  for (double t = 0; t < t_turn && !m.rig.StopRequested(); t += m.options.control_period_s)
    m.rig.Cycle("look-around", rate);
  for (int i = 0; i < 10 && !m.rig.StopRequested(); ++i) m.rig.Cycle("look-around");  // settle
  if (m.rig.StopRequested()) return;
  m.run.report.notes.push_back(fmt::format(
      "after the first goal the robot turned {:.0f} deg in place to map its surroundings",
      RadToDeg(m.options.look_around_rad)));
}

void Survey(Mission& m) {
  PhaseReport survey;
  const int visited = SurveyRoom(m.rig, m.options.survey_s, m.truth, m.progress, survey);
  m.run.report.phases.push_back(survey);
  m.run.report.notes.push_back(fmt::format(
      "before the kidnapping the robot surveyed the room for {:.0f} s (drove towards {} "
      "unmapped edges of its floor, {:.1f} m, {} collisions) to map the walls beyond the "
      "mapping range of the goal",
      survey.time_s, visited, survey.distance_m, survey.collisions));
}

// Phase 3 proper: carried to the chosen pose, the navigator localizes against `known` (the map
// it built, or the reference map it was given) and drives to the second goal (drawn at random
// near the pose when none was given, else the start).
void CarryAndRelocalize(Mission& m, const KidnapChoice& choice, const mapping::OccupancyGrid& known,
                        Point2 start, std::optional<Point2> goal2) {
  const std::string_view known_name = KnownMapName(m);
  MissionReport& report = m.run.report;
  const Pose2 pose = choice.pose;
  report.kidnap_pose = pose;
  report.notes.push_back(
      fmt::format("carried to ({:.2f}, {:.2f}, {:.0f} deg): {} knows {:.0f}% of the walls and "
                  "{:.0f}% of the floor in view there",
                  pose.x, pose.y, RadToDeg(pose.yaw_rad), known_name, 100.0 * choice.coverage.walls,
                  100.0 * choice.coverage.free));
  if (!goal2) goal2 = m.truth.RandomReachable(m.rng, pose.translation(), 3.0, 12.0);
  if (!goal2) goal2 = start;
  m.rig.sim().Teleport(pose);
  m.rig.nav().SetReferenceMap(known);
  m.rig.nav().LocalizeGlobally();
  PhaseReport phase3;
  phase3.goal = goal2;
  m.run.picture.goals.push_back(*goal2);
  (void)m.rig.nav().SetGoal(*goal2);
  RunPhase(m.rig, "kidnapped", m.options.phase_timeout_s, m.progress, phase3, m.truth);
  if (!phase3.localization_time_s) {
    report.notes.push_back(
        fmt::format("phase 3: the robot did not localize against {}", known_name));
  } else if (phase3.localization_error_m && *phase3.localization_error_m > 1.0) {
    report.notes.push_back(
        fmt::format("phase 3: the robot localized at a WRONG pose ({:.2f} m from the truth)",
                    *phase3.localization_error_m));
  }
  report.phases.push_back(phase3);
}

// Phase 3: after the first goal was reached, the look-around and the survey; then the
// kidnapping to a place the built map knows (skipped, and said, when there is none).
void Kidnap(Mission& m, const PhaseReport& phase2, Point2 start, std::optional<Point2> goal2) {
  if (phase2.reached && m.options.look_around_rad > 0) LookAround(m);
  if (phase2.reached && m.options.survey_s > 0 && !m.rig.StopRequested()) Survey(m);
  if (m.rig.StopRequested()) return;
  const mapping::OccupancyGrid known = m.reference ? *m.reference : m.rig.nav().MapSnapshot();
  const bool random_spot = m.options.kidnap_spot == "random";
  const Point2 here = m.rig.sim().TruePose().translation();
  const double range_m = m.config.nav.mapping.frame.max_range_m;
  auto choice = random_spot
                    ? PickRandomKidnapPose(m.rng, m.truth, known, here, m.rig.sim(), range_m)
                    : PickKidnapPose(m.rng, m.truth, known, here, m.rig.sim(), range_m);
  if (!choice) {
    m.run.report.notes.push_back(
        random_spot ? std::string("kidnapping skipped: no clear reachable place away from the "
                                  "walking people")
                    : fmt::format("kidnapping skipped: no clear place that {} knows well enough "
                                  "(70% of the walls and floor in view) away from the walking "
                                  "people",
                                  KnownMapName(m)));
    return;
  }
  if (random_spot)
    m.run.report.notes.push_back(
        "the kidnapping spot was drawn at random from the clear reachable floor, without "
        "looking at the map the robot relocalizes in (kidnap_spot random)");
  CarryAndRelocalize(m, *choice, known, start, goal2);
}

// The run's totals up to now.
void FillTotals(Rig& r, MissionReport& report) {
  report.sim_time_s = r.sim().TimeS();
  report.total_collisions = r.sim().CollisionCount();
  report.median_cycle_ms = internal::Median(r.cycle_ms());
}

// What the map picture shows now: the navigator's map, every cycle's row, the robot.
void FillPicture(Rig& r, RunPicture& picture) {
  picture.map = r.nav().MapSnapshot();
  picture.rows = r.rows();
  picture.robot = r.sim().TruePose();
  picture.robot_radius_m = PictureRadiusM(r.sim());
}

// The run so far, as an autosave keeps it: the phases finished, the notes and totals of this
// moment, the path being followed as the last path.
MissionRun SoFar(Mission& m) {
  MissionRun so_far;
  so_far.report = m.run.report;
  so_far.report.complete = false;
  FillTotals(m.rig, so_far.report);
  so_far.report.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - m.wall0).count();
  so_far.picture.paths = m.run.picture.paths;
  so_far.picture.goals = m.run.picture.goals;
  const nav::NavigatorState state = m.rig.nav().State();
  if (!state.path.waypoints.empty()) so_far.picture.paths.push_back(state.path.waypoints);
  FillPicture(m.rig, so_far.picture);
  return so_far;
}

// After every driving cycle: a stop request ends the run; else the autosave, when its time has
// come. Reads the run's state only, so the run is the same with or without it.
void WatchCycle(Mission& m) {
  if (m.rig.StopRequested()) return;
  if (m.hooks.stop) {
    if (auto why = m.hooks.stop()) {
      m.run.report.interrupted_by = *why;
      m.rig.RequestStop();
      return;
    }
  }
  const double period = m.options.autosave_period_s;
  if (!m.hooks.autosave || period <= 0) return;
  const double t = m.rig.sim().TimeS();
  if (t + 1e-9 < m.next_autosave_s) return;
  m.next_autosave_s = t + period;
  m.hooks.autosave(SoFar(m));
}

// The caller's cycle hooks with WatchCycle after its own after_cycle.
CycleHooks WatchedHooks(Mission& m, CycleHooks caller) {
  CycleHooks hooks = std::move(caller);
  hooks.after_cycle = [&m, after = std::move(hooks.after_cycle)](
                          Rig& rig, const nav::SensorInputs& in, nav::VelocityCommand command) {
    if (after) after(rig, in, command);
    WatchCycle(m);
  };
  return hooks;
}

// The run's totals, the notes on phases not reached, on a stop and on the recording, and what
// the output files show.
void FinishRun(Mission& m) {
  MissionReport& report = m.run.report;
  Rig& r = m.rig;
  FillTotals(r, report);
  if (!report.interrupted_by.empty())
    report.notes.push_back(fmt::format(
        "stopped by {} after {:.1f} s simulated: the phase in progress is reported as it stood, "
        "the later phases were not run",
        report.interrupted_by, report.sim_time_s));
  for (const auto& p : report.phases)
    if (!p.reached && p.name != "survey")  // a survey has no goal: it ends on time
      report.notes.push_back(fmt::format("phase {} not reached: {}", p.name, p.status));
  if (!m.options.record_dir.empty()) {
    // A recording that failed part way (a full disk) is said, not fatal: the run and its report
    // are worth more than the recording.
    auto frames = r.FinishRecording();
    report.notes.push_back(
        frames ? fmt::format("recorded {} frames in {}", *frames, m.options.record_dir)
               : "the recording stopped early: " + frames.error().ToString());
  }
  FillPicture(r, m.run.picture);
}

}  // namespace

Expected<MissionRun> RunMission(const MissionOptions& options, const RunConfig& config,
                                bool show_progress, MissionHooks hooks) {
  const auto wall0 = std::chrono::steady_clock::now();
  MissionRun run;
  run.report.robot = options.robot;
  auto world = sim::LoadWorld(options.world);
  if (!world) return tl::unexpected(world.error());
  run.report.world = world->name;
  if (auto ok = Validate(options); !ok) return tl::unexpected(ok.error());
  if (auto ok = nav::Validate(config.nav); !ok) return tl::unexpected(ok.error());
  auto named = ResolveNamedGoals(options, *world);
  if (!named) return tl::unexpected(named.error());
  auto reference = LoadReferenceMap(options.reference_map);
  if (!reference) return tl::unexpected(reference.error());

  // 1. Calibration.
  CameraChoiceReport camera_report;
  auto camera =
      ChooseCamera(options.camera_file,
                   {options.max_calibration_error_m, options.max_calibration_alpha_error_deg,
                    options.exact_camera_fallback},
                   *world, config.sim, config.camera, camera_report);
  if (!camera) return tl::unexpected(camera.error());
  run.report.camera_source = camera_report.source;
  run.report.calibration = camera_report.calibration;
  run.report.notes = camera_report.notes;

  auto truth = GroundTruth::Make(*world, config.nav, config.nav.mapping.grid.resolution_m);
  if (!truth) return tl::unexpected(Annotate(truth.error(), "true map"));
  auto rig = Rig::Create(*world, config.sim, config.nav, *camera, options.robot,
                         options.control_period_s, options.frame_every);
  if (!rig) return tl::unexpected(rig.error());
  if (!options.record_dir.empty()) {
    if (auto ok = (*rig)->StartRecording(options.record_dir, config.sim); !ok)
      return tl::unexpected(Annotate(ok.error(), "--record"));
  }
  std::mt19937_64 rng(options.seed ^ config.random_seed);
  Mission m{options,
            config,
            *truth,
            **rig,
            rng,
            {},
            run,
            hooks,
            wall0,
            (*rig)->sim().TimeS() + options.autosave_period_s,
            std::move(*reference)};
  m.rig.SetHooks(WatchedHooks(m, std::move(hooks.cycle)));

  // Goals: given, the world's, or random reachable ones.
  const Pose2 start = m.rig.sim().TruePose();
  auto goals = ChooseGoals(m, *named, *world, start.translation());
  if (!goals) return tl::unexpected(goals.error());
  const double budget_cycles =
      (options.kidnap ? 2.0 : 1.0) * options.phase_timeout_s / options.control_period_s;
  Progress progress("mission", static_cast<long>(budget_cycles), stderr, show_progress);
  long done = 0;
  m.progress = {&progress, &done};
  // 2. Go to the goal (or explore) from a known start.
  const PhaseReport phase2 = GoToFirstGoal(m, *goals);
  // 3. Kidnapped: carried to an unknown pose, localize against the map built so far.
  if (options.kidnap && !m.rig.StopRequested())
    Kidnap(m, phase2, start.translation(), goals->second);
  const nav::NavigatorState final_state = m.rig.nav().State();
  if (!final_state.path.waypoints.empty()) run.picture.paths.push_back(final_state.path.waypoints);
  progress.Finish(final_state.status_text);
  FinishRun(m);
  run.report.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return run;
}

}  // namespace floornav::eval
