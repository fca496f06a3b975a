#include "floornav/eval/acceptance.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <random>

#include "floornav/core/progress.h"
#include "floornav/eval/camera_choice.h"
#include "floornav/eval/ground_truth.h"
#include "floornav/eval/phase.h"
#include "floornav/sim/camera_model.h"
#include "floornav/sim/crowd.h"
#include "floornav/sim/world.h"

namespace floornav::eval {

namespace {

// One world's run: its truth, its rig and the camera (the exact simulated one, or in
// continuous mode the world's own calibration).
struct WorldRun {
  const AcceptanceOptions& options;
  const RunConfig& config;
  const sim::World& world;
  const GroundTruth& truth;
  const camera::FloorCamera& camera;
  Rig& rig;
  std::mt19937_64& rng;
  const std::string& camera_source;
};

constexpr double kGyroStillS = 3.0;

// The people added to a world: options.people, or by default kDefaultMapPeople in a ROS map
// world and none in a world with people of its own.
int CrowdSize(const AcceptanceOptions& o, const sim::World& world) {
  if (o.people >= 0) return o.people;
  return world.grid_walls ? kDefaultMapPeople : 0;
}

// The camera of a world's run: the exact simulated camera, or in continuous mode the
// calibration procedure's result in that world (the exact camera only when the procedure
// fails, and `source` says so).
Expected<camera::FloorCamera> WorldCamera(const AcceptanceOptions& o, const RunConfig& config,
                                          const sim::World& world, std::string& source) {
  if (!o.continuous) {
    source = "exact simulated camera";
    return sim::TrueFloorCamera(config.sim.camera);
  }
  CameraChoiceReport report;
  // No limit against the truth: a real robot has only its calibration.
  const CameraChoiceLimits any{1e9, 1e9};
  auto camera = ChooseCamera(std::nullopt, any, world, config.sim, config.camera, report);
  source = report.source;
  return camera;
}

// The crowd of world number wi: its own draw of the run's seed.
sim::CrowdOptions CrowdFor(const AcceptanceOptions& o, std::size_t wi, int count) {
  sim::CrowdOptions crowd;
  crowd.count = count;
  crowd.seed = o.seed * 104729 + wi;
  return crowd;
}

// The navigator's current path, as a picture's list of paths (empty: none).
std::vector<std::vector<Point2>> CurrentPaths(Rig& r) {
  const nav::NavigatorState s = r.nav().State();
  if (s.path.waypoints.empty()) return {};
  return {s.path.waypoints};
}

// A random goal between the distances from o.start, else at any distance. When there is none
// (the last goal left the robot where the planner's robot cannot stand: pressed into a corner,
// or in a pocket of free space too small for a goal), the robot is carried to the nearest open
// spot connected to the world's start, as an operator would, and o says so; in continuous mode
// nobody carries it and the goal is drawn from that spot. kNoPath when even then there is no
// goal.
Expected<Point2> ChooseGoal(WorldRun& w, GoalOutcome& o) {
  const AcceptanceOptions& options = w.options;
  auto goal = w.truth.RandomReachable(w.rng, o.start, options.min_goal_distance_m,
                                      options.max_goal_distance_m);
  if (!goal) goal = w.truth.RandomReachable(w.rng, o.start, 0.5, 1e9);
  if (!goal && options.continuous) {
    // Nobody carries the robot: the goal is drawn from the nearest open spot, and the
    // navigator has to get out of where it stands by itself.
    const Point2 world_start = w.world.start.translation();
    const auto open = w.truth.NearestOpen(
        o.start, 5.0, [&](Point2 p) { return w.truth.Shortest(p, world_start).has_value(); });
    if (open)
      goal = w.truth.RandomReachable(w.rng, *open, options.min_goal_distance_m,
                                     options.max_goal_distance_m);
  }
  if (!goal && !options.continuous) {
    const Point2 world_start = w.world.start.translation();
    const auto open = w.truth.NearestOpen(
        o.start, 5.0, [&](Point2 p) { return w.truth.Shortest(p, world_start).has_value(); });
    if (open) {
      o.carried_m = Distance(*open, o.start);
      w.rig.sim().Teleport({open->x, open->y, w.rig.sim().TruePose().yaw_rad});
      w.rig.ResetNavigator(w.camera, w.config.nav);
      o.start = *open;
      goal = w.truth.RandomReachable(w.rng, o.start, options.min_goal_distance_m,
                                     options.max_goal_distance_m);
      if (!goal) goal = w.truth.RandomReachable(w.rng, o.start, 0.5, 1e9);
    }
  }
  if (!goal)
    return MakeError(ErrorCode::kNoPath, "{}: no reachable goal from ({:.2f}, {:.2f})",
                     w.world.name, o.start.x, o.start.y);
  return *goal;
}

// Continuous mode, after a goal the navigator gave up on or ran out of time for: it may be
// lost (or stuck). It says so, takes the map it built as its reference and relocalizes
// against it from its own estimate (the kidnapped robot's procedure, paper §5, with the
// navigator's estimate check) before the next goal; when no pose is accepted it goes on with
// its dead-reckoned estimate, as a robot does that cannot do better.
void RelocalizeAgainstBuiltMap(WorldRun& w, int gi, GoalOutcome& o) {
  nav::Navigator& nav = w.rig.nav();
  nav.Cancel();
  nav.SetReferenceMap(nav.MapSnapshot());
  const Pose2 T_map_odom_before = nav.State().T_map_odom;
  if (!nav.RelocalizeFromEstimate()) return;
  o.relocalization_tried = true;
  PhaseReport p;
  RunPhase(w.rig, fmt::format("relocalize{}", gi + 1),
           w.config.nav.relocalization.global_timeout_s + 10.0, {}, p, w.truth);
  o.collisions += p.collisions;
  const nav::NavigatorState s = nav.State();
  o.relocalized = p.localization_time_s.has_value() && s.localized && s.mode != nav::Mode::kFailed;
  if (o.relocalized && p.localization_error_m) o.relocalization_error_m = *p.localization_error_m;
  if (!s.localized) nav.SetPose(T_map_odom_before * s.T_odom_base);
}

// Goal number gi + 1 from where the robot stands: chosen, driven to, judged.
Expected<GoalOutcome> RunGoal(WorldRun& w, int gi) {
  GoalOutcome o;
  o.world = w.world.name;
  o.start = w.rig.sim().TruePose().translation();
  const bool reset = !w.options.keep_map && !w.options.continuous;
  if (reset && gi > 0) w.rig.ResetNavigator(w.camera, w.config.nav);
  auto goal = ChooseGoal(w, o);
  if (!goal && w.options.continuous) {
    // Nobody carries the robot: the goal fails where it stands and the run goes on.
    o.goal = o.start;
    o.status = goal.error().message;
    return o;
  }
  if (!goal) return tl::unexpected(goal.error());
  o.goal = *goal;
  o.shortest_path_m = w.truth.Shortest(o.start, o.goal).value_or(0.0);
  (void)w.rig.nav().SetGoal(o.goal);
  PhaseReport p;
  p.goal = o.goal;
  RunPhase(w.rig, fmt::format("goal{}", gi + 1), w.options.goal_timeout_s, {}, p, w.truth);
  o.reached = p.reached;  // the navigator's word and the truth (RunPhase)
  o.collisions = p.collisions;
  o.time_s = p.time_s;
  o.distance_m = p.distance_m;
  o.path_ratio = o.shortest_path_m > 0.05 ? o.distance_m / o.shortest_path_m : NAN;
  o.status = p.status;
  o.goal_error_m = p.goal_error_m;
  o.final_position_error_m = p.final_position_error_m;
  o.final_yaw_error_rad = p.final_yaw_error_rad;
  o.false_reached = p.claimed_reached && !p.reached;
  if (w.options.continuous && !p.claimed_reached)
    RelocalizeAgainstBuiltMap(w, gi, o);
  else if (w.options.continuous && w.options.reference_every_goal)
    w.rig.nav().SetReferenceMap(w.rig.nav().MapSnapshot());
  return o;
}

// The picture of a missed goal: its map, its own rows, the last path, the start and the goal.
RunPicture MissedGoalPicture(Rig& r, int goal_number, const GoalOutcome& o) {
  const std::string phase = fmt::format("goal{}", goal_number);
  RunPicture picture{.map = r.nav().MapSnapshot(),
                     .rows = {},
                     .paths = CurrentPaths(r),
                     .goals = {o.start, o.goal},
                     .robot = r.sim().TruePose(),
                     .robot_radius_m = PictureRadiusM(r.sim())};
  for (const TrajectoryRow& row : r.rows())
    if (row.phase == phase) picture.rows.push_back(row);
  return picture;
}

// Sums over the reached goals, for the means.
struct ReachedSums {
  int reached = 0;
  double time_s = 0.0;
  double path_ratio = 0.0;
  int path_ratios = 0;
};

// Every goal of one world; appends the goals and the world's summary to the report and adds
// the world's sums to `sums`.
Expected<void> RunWorld(WorldRun& w, const AcceptanceOutputs& outputs, Progress& progress,
                        long& done, AcceptanceReport& report, ReachedSums& sums) {
  AcceptanceReport::WorldSummary ws;
  ws.world = w.world.name;
  ws.people = static_cast<int>(w.world.people.size());
  ws.camera = w.camera_source;
  ReachedSums world_sums;
  for (int gi = 0; gi < w.options.goals_per_world; ++gi) {
    auto o = RunGoal(w, gi);
    if (!o) return tl::unexpected(o.error());
    ++ws.goals;
    ws.collisions += o->collisions;
    ws.false_reached += o->false_reached;
    ws.lost += o->relocalization_tried;
    ws.relocalized += o->relocalized;
    if (o->reached) {
      ++ws.reached;
      world_sums.time_s += o->time_s;
      if (std::isfinite(o->path_ratio)) {
        world_sums.path_ratio += o->path_ratio;
        ++world_sums.path_ratios;
      }
    }
    if (outputs.missed_goal && (!o->reached || o->collisions > 0)) {
      if (auto ok = outputs.missed_goal(w.world.name, gi + 1, MissedGoalPicture(w.rig, gi + 1, *o));
          !ok)
        return tl::unexpected(ok.error());
    }
    report.goals.push_back(*o);
    progress.Update(++done, fmt::format("{} goal {}: {}", w.world.name, gi + 1,
                                        o->reached ? "reached" : "failed"));
  }
  if (outputs.world_done) {
    RunPicture picture{.map = w.rig.nav().MapSnapshot(),
                       .rows = w.rig.rows(),
                       .paths = CurrentPaths(w.rig),
                       .goals = {},
                       .robot = w.rig.sim().TruePose(),
                       .robot_radius_m = PictureRadiusM(w.rig.sim())};
    for (const auto& g : report.goals)
      if (g.world == w.world.name) picture.goals.push_back(g.goal);
    std::vector<std::vector<Point2>> people;
    for (const sim::Person& person : w.world.people) people.push_back(person.waypoints);
    if (auto ok = outputs.world_done(w.world.name, picture, people); !ok) return ok;
  }
  ws.mean_time_s = ws.reached > 0 ? world_sums.time_s / ws.reached : 0.0;
  ws.mean_path_ratio =
      world_sums.path_ratios > 0 ? world_sums.path_ratio / world_sums.path_ratios : 0.0;
  sums.time_s += world_sums.time_s;
  sums.reached += ws.reached;
  sums.path_ratio += world_sums.path_ratio;
  sums.path_ratios += world_sums.path_ratios;
  report.total_goals += ws.goals;
  report.total_reached += ws.reached;
  report.total_collisions += ws.collisions;
  report.total_false_reached += ws.false_reached;
  report.worlds.push_back(ws);
  return {};
}

}  // namespace

Expected<AcceptanceReport> RunAcceptance(const AcceptanceOptions& options, const RunConfig& config,
                                         bool show_progress, const AcceptanceOutputs& outputs) {
  const auto wall0 = std::chrono::steady_clock::now();
  AcceptanceReport report;
  report.keep_map = options.keep_map || options.continuous;
  report.continuous = options.continuous;
  if (auto ok = nav::Validate(config.nav); !ok) return tl::unexpected(ok.error());
  const long total = static_cast<long>(options.worlds.size()) * options.goals_per_world;
  Progress progress("acceptance", total, stderr, show_progress);
  long done = 0;
  ReachedSums sums;
  for (std::size_t wi = 0; wi < options.worlds.size(); ++wi) {
    auto world = sim::LoadWorld(options.worlds[wi]);
    if (!world) return tl::unexpected(world.error());
    // Calibrated before the crowd comes in (nobody walks across the square).
    std::string camera_source;
    auto camera = WorldCamera(options, config, *world, camera_source);
    if (!camera) return tl::unexpected(camera.error());
    // The world's own people stay (they are part of the test); a crowd joins them.
    const int people = CrowdSize(options, *world);
    if (auto ok = sim::AddCrowd(*world, CrowdFor(options, wi, people)); !ok)
      return tl::unexpected(ok.error());
    auto truth = GroundTruth::Make(*world, config.nav, config.nav.mapping.grid.resolution_m);
    if (!truth) return tl::unexpected(Annotate(truth.error(), "true map"));
    auto rig = Rig::Create(*world, config.sim, config.nav, *camera, options.robot,
                           options.control_period_s, options.frame_every);
    if (!rig) return tl::unexpected(rig.error());
    // The operator gives the start pose once (continuous mode), or every goal starts on it.
    (*rig)->StartNavigatorOnTheTruth();
    // A robot with a gyro stands still a moment after power-up: the navigator learns its bias.
    if (config.sim.gyro.enabled)
      for (double t = 0; t < kGyroStillS; t += options.control_period_s) (*rig)->Cycle("still");
    std::mt19937_64 rng(options.seed * 7919 + wi);
    WorldRun w{options, config, *world, *truth, *camera, **rig, rng, camera_source};
    if (auto ok = RunWorld(w, outputs, progress, done, report, sums); !ok)
      return tl::unexpected(ok.error());
  }
  progress.Finish();
  report.reached_fraction =
      report.total_goals > 0 ? static_cast<double>(report.total_reached) / report.total_goals : 0;
  report.mean_time_s = sums.reached > 0 ? sums.time_s / sums.reached : 0.0;
  report.mean_path_ratio = sums.path_ratios > 0 ? sums.path_ratio / sums.path_ratios : 0.0;
  report.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return report;
}

}  // namespace floornav::eval
