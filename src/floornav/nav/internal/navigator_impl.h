// The navigator's state and cycle (navigator.cc), shared with its relocalization procedure
// (navigator_localization.cc). Private to the nav module.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_set>
#include <utility>
#include <vector>

#include "floornav/core/check.h"
#include "floornav/mapping/sonar_votes.h"
#include "floornav/nav/grid_tools.h"
#include "floornav/nav/navigator.h"

namespace floornav::nav {

namespace detail {

inline constexpr double kInf = std::numeric_limits<double>::infinity();
// No path to the goal: obstacles forgotten beyond these distances from the robot (weakly seen
// ones at the second failed plan, all at the third; see OnPlanFailure).
inline constexpr double kForgetWeakBeyondM = 1.0;
// Obstacles nearer the robot are never forgotten (ForgetObstacles' last resort) nor released
// (ReleaseTransientObstacles).
inline constexpr double kForgetAllBeyondM = 1.5;
// NoteTransientObstacles looks this far behind an obstacle cell for floor seen free: past a
// person's body (0.44 m across in the simulator's worlds), on the floor they hide.
inline constexpr double kTransientBehindM = 0.6;

inline double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The planner's options with `safety_margin_m` (the navigator's, or a squeeze margin).
inline planning::PlannerOptions NavPlannerOptions(const NavigatorOptions& o,
                                                  double safety_margin_m) {
  planning::PlannerOptions p = o.planning;
  p.robot_width_m = o.robot_width_m;
  p.safety_margin_m = safety_margin_m;
  p.unknown = "free";
  p.unknown_cost = o.unknown_cost;
  return p;
}

// The front clearance below which the segmentation's floor reference (vision::
// FloorReferenceTopRow, in the patch's centre column) holds whatever the sonar sees ahead:
// how far that row reaches on the floor, less base_link to the bumper. Infinity when the row
// sees above the horizon; 0 (never) when the frame is too small for the segmentation, which
// then refuses every frame anyway. `vision`: resolved.
inline double ReferenceClearanceM(const camera::FloorCamera& camera,
                                  const vision::SegmentationOptions& vision, double robot_front_m) {
  const auto v = vision::FloorReferenceTopRow({camera.width_px, camera.height_px}, vision);
  if (!v) return 0.0;
  const double u = vision.patch_center_x_frac * camera.width_px;
  const std::optional<Point2> p = camera::PixelToBase(camera, Point2{u, *v});
  return p ? p->x - robot_front_m : kInf;
}

// The sonar votes the live map takes: all of them with mapping.use_sonar, else free space only
// with sonar_clearing (no echo arcs, stopping sonar_clearing_gap_m short of the echo), else
// none.
inline std::optional<mapping::SonarVoteOptions> LiveSonarVotes(const NavigatorOptions& o) {
  if (o.mapping.use_sonar) return o.mapping.sonar;
  if (!o.sonar_clearing) return std::nullopt;
  mapping::SonarVoteOptions clearing = o.mapping.sonar;
  clearing.vote_echo = false;
  clearing.free_gap_m = o.sonar_clearing_gap_m;
  return clearing;
}

}  // namespace detail

struct Navigator::Impl {
  struct SonarObstacle {
    Point2 p_map;
    Timestamp expires{0};
  };
  enum class RecoveryStep { kBackOff, kLookAround };
  enum class LocalizePhase { kTurn, kFace, kMove };

  Impl(camera::FloorCamera cam, NavigatorOptions opts,
       const std::vector<robot::SonarTransducer>& sonar_layout)
      : camera(std::move(cam)),
        options(std::move(opts)),
        layout(sonar_layout),
        segmenter(options.vision),
        integrator(camera, options.mapping.frame, options.mapping.grid.resolution_m),
        live(options.mapping.grid),
        local(options.mapping.grid),
        planner(detail::NavPlannerOptions(options, options.safety_margin_m)),
        follower(options.follower),
        tracker(camera, options.tracking),
        wall_heading(options.wall_heading),
        floor_odometry(camera, options.floor_odometry),
        reference_clearance_m(
            detail::ReferenceClearanceM(camera, segmenter.options(), options.safety.robot_front_m)),
        sonar_votes(detail::LiveSonarVotes(options)),
        echo_memory(options.safety) {}

  // --- configuration and modules ---
  camera::FloorCamera camera;
  NavigatorOptions options;
  std::vector<robot::SonarTransducer> layout;
  vision::FloorSegmenter segmenter;
  mapping::FrameIntegrator integrator;
  mapping::VoteGrid live;   // map frame
  mapping::VoteGrid local;  // odom frame, recent travel (relocalization)
  planning::VisibilityPlanner planner;
  std::optional<planning::VisibilityPlanner> spare_planner;  // the other margin's (SetSqueeze)
  std::optional<mapping::OccupancyGrid> reference;
  std::unique_ptr<localization::MapMatcher> matcher;
  PathFollower follower;
  ScanTracker tracker;
  WallHeading wall_heading;
  FloorOdometry floor_odometry;
  Pose2 floor_odometry_prev_odom;   // T_odom_base at the floor odometry's previous frame
  double odom_angular_radps = 0.0;  // the last odometry's yaw rate
  double odom_linear_mps = 0.0;     // ... and speed
  double reference_clearance_m;     // detail::ReferenceClearanceM
  std::optional<mapping::SonarVoteOptions> sonar_votes;  // detail::LiveSonarVotes
  EchoMemory echo_memory;  // the sweep guard's recent echoes (safety.echo_memory_s)
  // The local map's frame against odometry: identity until the tracker corrects it (while
  // localizing), then kept rigid to the map frame.
  Pose2 T_local_odom;

  // --- state ---
  NavigatorState st;
  Mode paused_from = Mode::kIdle;
  bool have_time = false;
  Timestamp now{0};
  Timestamp last_time{0};
  bool have_odom = false;
  std::optional<Pose2> pending_pose;  // SetPose before the first odometry
  bool have_frame_time = false;
  Timestamp last_frame_time{0};
  cv::Mat last_mask;
  cv::Mat last_frame;
  std::uint64_t checked_map_version = 0;
  Timestamp last_path_check{0};
  Timestamp last_improvement_check{0};
  Timestamp last_frontier_check{0};
  Timestamp last_failure{0};
  Timestamp goal_start{0};
  bool replan_requested = false;
  bool first_plan_of_goal = true;
  int plan_failures = 0;
  int large_corrections = 0;    // AgreeingLargeCorrection's count of agreeing refused matches
  Pose2 last_large_correction;  // ... and the last one's correction (base_link)
  // Live-map cells ForgetWeakestBarrier forgot during this goal (CellKey).
  std::unordered_set<std::int64_t> forgotten_cells;
  // Live-map obstacle cells standing on floor the camera saw free (NoteTransientObstacles;
  // ReleaseTransientObstacles), by CellKey, with when a frame last voted them occupied.
  struct TransientCell {
    mapping::CellIndex cell;
    Timestamp last_seen;
  };
  std::unordered_map<std::int64_t, TransientCell> transient_cells;
  std::vector<mapping::OccupiedVote> occupied_votes;  // the last frame's (reused buffer)
  Timestamp last_transient_check{0};
  bool squeezing = false;  // the planner uses replanning.squeeze_margin_m (SetSqueeze)
  Point2 squeeze_start;    // where the robot stood when it started squeezing
  std::vector<SonarObstacle> sonar_obstacles;
  SafetyAssessment safety;
  Timestamp safety_time{0};
  bool have_safety = false;
  bool blocked = false;
  Timestamp blocked_since{0};
  std::optional<Timestamp> stall_since;  // forward commanded, the wheels not moving, since
  Timestamp last_front_blocked{0};
  int marks_while_blocked = 0;  // sonar marks since this block began
  // Giving way to a mover (SafetyOptions::give_way_s): the recent front echoes, and the end of
  // the current wait.
  struct FrontEcho {
    Timestamp time;
    Pose2 T_odom_base;
    double clearance_m = 0.0;
  };
  std::deque<FrontEcho> front_echoes;
  std::optional<Timestamp> give_way_until;
  bool gave_way = false;  // during this block
  // Sweep guard: an opposite turn chosen because the wanted one would hit, kept for a while
  // (turning back and forth at a wall would not get anywhere).
  std::optional<VelocityCommand> guard_turn;
  Timestamp guard_turn_until{0};
  // Progress and recovery.
  double best_remaining = detail::kInf;
  Timestamp progress_time{0};
  Point2 progress_position;  // where the robot was at progress_time
  int consecutive_recoveries = 0;
  RecoveryStep recovery_step = RecoveryStep::kBackOff;
  Timestamp recovery_step_start{0};
  Pose2 recovery_start_odom;
  double recovery_turned = 0.0;
  bool recovery_back_off_only = false;  // a sonar block: back off and replan, no look around
  Pose2 last_odom_pose;
  // Exploration.
  bool explore_paper = false;
  // Frontier exploration turns a full circle before it calls an exploration complete (at the
  // start the camera has seen nothing but the view ahead): set when that look-around is done,
  // cleared when a frontier is chosen.
  bool explore_looked_around = false;
  Point2 paper_goal;
  std::vector<Point2> visited_frontiers;
  Timestamp explore_start{0};
  // Localization.
  LocalizePhase localize_phase = LocalizePhase::kTurn;
  Timestamp localize_start{0};
  Timestamp last_localize_attempt{0};
  double localize_turned = 0.0;
  double localize_moved = 0.0;
  int localize_attempts_here = 0;      // matches since the last full turn began
  std::vector<Point2> localize_spots;  // where it turned (local map frame)
  double localize_move_yaw = 0.0;      // odom frame
  double localize_move_m = 0.0;
  int confirmations = 0;
  std::string last_localize_reason;  // the last match's outcome, for the failure message
  Pose2 last_candidate;
  // The kidnapped robot's matcher (relocalization.global_correlative_*), built at the first
  // match after LocalizeGlobally.
  std::unique_ptr<localization::MapMatcher> global_matcher;
  Timestamp last_track{0};
  double local_travel = 0.0;
  double trajectory_last_yaw = 0.0;
  bool home_set = false;

  double Seconds(Timestamp a, Timestamp b) const { return ToSeconds(a - b); }

  bool Moving(Mode m) const {
    return m == Mode::kGoTo || m == Mode::kExplore || m == Mode::kReturnHome;
  }

  void SetStatus(std::string text) { st.status_text = std::move(text); }

  void ResetProgress() {
    best_remaining = detail::kInf;
    progress_time = now;
    progress_position = st.T_map_base.translation();
  }

  void StartGoal(Mode mode) {
    st.mode = mode;
    follower.Clear();
    st.path = {};
    goal_start = now;
    first_plan_of_goal = true;
    plan_failures = 0;
    forgotten_cells.clear();
    SetSqueeze(false);
    consecutive_recoveries = 0;
    replan_requested = true;
    last_improvement_check = now;
    give_way_until.reset();
    gave_way = false;
    ResetProgress();
  }

  // Switches the planner between the safety margin and replanning.squeeze_margin_m. The other
  // one is kept with its map, so switching back costs an incremental update, not a rebuild
  // (every plan refreshes the planner's map first: RefreshPlannerMap).
  void SetSqueeze(bool on) {
    if (squeezing == on) return;
    squeezing = on;
    squeeze_start = st.T_map_base.translation();
    if (!spare_planner)
      spare_planner.emplace(
          detail::NavPlannerOptions(options, on ? SqueezeMarginM() : options.safety_margin_m));
    std::swap(planner, *spare_planner);
  }

  // replanning.squeeze_margin_m with a reference map, live_squeeze_margin_m without.
  double SqueezeMarginM() const {
    return reference ? options.replanning.squeeze_margin_m
                     : options.replanning.live_squeeze_margin_m;
  }

  void SetDrivingStatus() {
    SetStatus(fmt::format("driving to ({:.2f}, {:.2f}), {:.1f} m{}", st.goal->x, st.goal->y,
                          st.path.length_m,
                          squeezing ? fmt::format(" (no path with the {:.2f} m safety margin: "
                                                  "planned with {:.2f} m)",
                                                  options.safety_margin_m, SqueezeMarginM())
                                    : ""));
  }

  void Fail(const std::string& why) {
    st.mode = Mode::kFailed;
    follower.Clear();
    SetStatus("failed: " + why);
  }

  // --- maps ---

  std::vector<Point2> ActiveSonarPoints() {
    std::vector<Point2> points;
    sonar_obstacles.erase(std::remove_if(sonar_obstacles.begin(), sonar_obstacles.end(),
                                         [&](const SonarObstacle& o) { return o.expires <= now; }),
                          sonar_obstacles.end());
    points.reserve(sonar_obstacles.size());
    for (const auto& o : sonar_obstacles) points.push_back(o.p_map);
    return points;
  }

  mapping::OccupancyGrid ComposeGrid(const std::vector<Point2>& include) {
    const mapping::OccupancyGrid live_grid = live.ToOccupancyGrid();
    return ComposePlanningGrid(reference ? &*reference : nullptr, live_grid, ActiveSonarPoints(),
                               include, options.replanning.planning_pad_m,
                               options.mapping.grid.resolution_m, 4.0);
  }

  // Brings the planner's map up to date with the live map (and the goal's surroundings).
  Expected<void> RefreshPlannerMap() {
    std::vector<Point2> include = {st.T_map_base.translation()};
    if (st.goal) include.push_back(*st.goal);
    const auto t0 = std::chrono::steady_clock::now();
    const mapping::OccupancyGrid grid = ComposeGrid(include);
    auto ok = planner.HasMap() ? planner.UpdateMap(grid) : planner.SetMap(grid);
    st.timings.plan_ms = detail::MsSince(t0);
    return ok;
  }

  Expected<planning::PlanResult> PlanToGoal() {
    FLOORNAV_CHECK(st.goal.has_value());
    if (auto ok = RefreshPlannerMap(); !ok) return tl::unexpected(ok.error());
    const auto t0 = std::chrono::steady_clock::now();
    auto result = planner.Plan(st.T_map_base.translation(), *st.goal);
    if (!result && result.error().code == ErrorCode::kGoalBlocked) {
      // A goal in the grown zone of a wall (not in the wall itself): the nearest point the
      // robot can stand on, within goal_shift_m, stands in for it.
      if (const auto shifted = ShiftedGoal()) {
        auto again = planner.Plan(st.T_map_base.translation(), *shifted);
        if (again) result = std::move(again);
      }
    }
    st.timings.plan_ms += detail::MsSince(t0);
    ++st.timings.plans;
    const double squeeze = SqueezeMarginM();
    if (!result && result.error().code == ErrorCode::kNoPath && st.mode != Mode::kExplore &&
        !squeezing && squeeze >= 0 && squeeze < options.safety_margin_m) {
      SetSqueeze(true);
      auto squeezed = PlanToGoal();
      if (squeezed) return squeezed;
      SetSqueeze(false);
    }
    return result;
  }

  std::optional<Point2> ShiftedGoal() const {
    const double max_shift = options.replanning.goal_shift_m;
    if (!st.goal || max_shift <= 0 || !planner.HasMap()) return std::nullopt;
    const Point2 g = *st.goal;
    if (live.StateAt(g) == mapping::CellState::kOccupied) return std::nullopt;
    if (reference && reference->StateAt(g) == mapping::CellState::kOccupied) return std::nullopt;
    const planning::CSpaceGrid& cspace = planner.CSpace();
    const double step = options.mapping.grid.resolution_m;
    for (double r = step; r <= max_shift + 1e-9; r += step) {
      const int n = std::max(8, static_cast<int>(std::ceil(2 * kPi * r / step)));
      for (int k = 0; k < n; ++k) {
        const double a = 2 * kPi * k / n;
        const Point2 p = g + r * Point2{std::cos(a), std::sin(a)};
        if (!cspace.IsBlocked(p)) return p;
      }
    }
    return std::nullopt;
  }

  void AdoptPath(const planning::PlanResult& result) {
    std::vector<Point2> waypoints = result.path.waypoints;
    if (result.start_escaped) waypoints.insert(waypoints.begin(), st.T_map_base.translation());
    planning::Path path{waypoints, PolylineLength(waypoints)};
    if (!first_plan_of_goal) ++st.timings.replans;
    first_plan_of_goal = false;
    const bool final_goal = st.mode != Mode::kExplore || explore_paper;
    follower.SetPath(waypoints, final_goal ? st.goal_yaw_rad : std::nullopt);
    st.path = path;
    // Progress is measured along the new path, but a new path is no progress by itself: the
    // stuck clock keeps running unless the robot moved since it was last reset (a robot that
    // replans every cycle in front of an obstacle must still be found stuck).
    best_remaining = detail::kInf;
    if (Distance(st.T_map_base.translation(), progress_position) >=
        options.recovery.stuck_progress_m) {
      progress_time = now;
      progress_position = st.T_map_base.translation();
    }
  }

  // --- frames, sonar ---

  void ProcessFrame(const robot::Frame& frame) {
    if (frame.bgr.empty()) return;
    if (have_frame_time && options.frame_min_period_s > 0 &&
        Seconds(now, last_frame_time) < options.frame_min_period_s)
      return;
    const auto t0 = std::chrono::steady_clock::now();
    auto mask = segmenter.Segment(frame.bgr);
    st.timings.segment_ms = detail::MsSince(t0);
    if (!mask) {
      SetStatus("frame skipped: " + mask.error().message);
      return;
    }
    have_frame_time = true;
    last_frame_time = now;
    last_mask = *mask;
    last_frame = frame.bgr;
    ++st.timings.frames;
    const bool facing = FacingObstacle();
    MeasureFloorMotion(facing);
    if (facing) {
      ++st.timings.frames_facing_obstacle;
      return;
    }
    TrackFrame();
    const auto t1 = std::chrono::steady_clock::now();
    bool changed = false;
    if (st.localized) {
      const bool track = options.replanning.transient_obstacle_s > 0;
      auto stats =
          integrator.Integrate(last_mask, st.T_map_base, live, track ? &occupied_votes : nullptr);
      if (!stats) {
        SetStatus("frame skipped: " + stats.error().message);
      } else if (stats->free_cells + stats->occupied_cells > 0) {
        changed = true;
        if (track) NoteTransientObstacles();
      }
    }
    if (reference) {
      (void)integrator.Integrate(last_mask, T_local_odom * st.T_odom_base, local);
    }
    st.timings.integrate_ms = detail::MsSince(t1);
    if (changed) ++st.map_version;
  }

  // The last frame's obstacle votes on floor seen free before, with floor seen free all the way
  // behind it too (kTransientBehindM farther from the robot), start a transient cell: an
  // obstacle standing on open floor. Any obstacle vote on a transient cell renews it. Behind a
  // wall's foot lies the wall (never seen as floor, or mapped from its other side), so a wall cell
  // that flips from free to occupied as the view changes is not one.
  void NoteTransientObstacles() {
    const int free_threshold = options.mapping.grid.free_threshold;
    const Point2 robot = st.T_map_base.translation();
    for (const mapping::OccupiedVote& v : occupied_votes) {
      const std::int64_t key = CellKey(v.cell);
      if (auto it = transient_cells.find(key); it != transient_cells.end()) {
        it->second.last_seen = now;
      } else if (v.vote_before >= free_threshold && FreeBehind(v.cell, robot)) {
        transient_cells[key] = {v.cell, now};
      }
    }
  }

  // Whether every live-map cell from just past `cell` to kTransientBehindM beyond it, on the
  // line from `from`, was seen free.
  bool FreeBehind(mapping::CellIndex cell, Point2 from) const {
    const Point2 c = live.CellCenter(cell);
    const double d = Distance(c, from);
    if (d < 1e-6) return false;
    const Point2 dir = (1.0 / d) * (c - from);
    const double step = 0.5 * options.mapping.grid.resolution_m;
    const int free_threshold = options.mapping.grid.free_threshold;
    for (double s = step; s <= detail::kTransientBehindM + 1e-9; s += step) {
      const mapping::CellIndex b = live.CellAt(c + s * dir);
      if (b.x == cell.x && b.y == cell.y) continue;
      if (live.VoteAt(b) < free_threshold) return false;
    }
    return true;
  }

  // A static world does not put obstacles on floor the camera saw free: those are people (one
  // standing in a door closes it), or a wall mapped a little off. Such a cell no frame has
  // voted occupied for replanning.transient_obstacle_s becomes unknown (planned as free), and
  // the path checks find the way through it again; the camera puts it back if it is still
  // there. A cell seen as floor again leaves the list. Checked once a second.
  void ReleaseTransientObstacles() {
    const double hold_s = options.replanning.transient_obstacle_s;
    if (hold_s <= 0 || transient_cells.empty() || Seconds(now, last_transient_check) < 1.0) return;
    last_transient_check = now;
    const int occupied = options.mapping.grid.occupied_threshold;
    const int free_threshold = options.mapping.grid.free_threshold;
    int released = 0;
    const Point2 robot = st.T_map_base.translation();
    for (auto it = transient_cells.begin(); it != transient_cells.end();) {
      const int v = live.VoteAt(it->second.cell);
      const bool unseen = Seconds(now, it->second.last_seen) >= hold_s;
      if (unseen && v >= free_threshold) {  // seen as floor again
        it = transient_cells.erase(it);
        continue;
      }
      // Near the robot an obstacle it cannot see (behind it, beside the body) stays: the sweep
      // guard and the planner's way out need it, and a person there is the sonar's business.
      if (unseen && v <= occupied &&
          Distance(live.CellCenter(it->second.cell), robot) >= detail::kForgetAllBeyondM) {
        live.SetVote(it->second.cell, 0);
        ++released;
      }
      ++it;
    }
    if (released > 0) ++st.map_version;
  }

  // Whether the sonar finds an obstacle inside the segmentation's floor reference (see
  // NavigatorTuning::skip_frames_facing_obstacle).
  bool FacingObstacle() const {
    if (!options.skip_frames_facing_obstacle || !have_safety) return false;
    return safety.front_clearance_m < reference_clearance_m;
  }

  // Pose tracking of the frame in last_mask (TrackingOptions), then the wall-heading reference
  // (WallHeadingOptions): corrects T_map_odom (or, while localizing, T_local_odom) before the
  // frame is integrated.
  void TrackFrame() {
    const bool track_local = !st.localized && reference && options.tracking.local_map;
    // The turn-rate gate applies while mapping without a reference map only: in a fast turn
    // the view sweeps onto walls mapped moments ago or not at all, whereas the walls of a
    // reference map are known, and matching them in turns is what recovers a heading error.
    // A frame whose motion the floor odometry measured is matched (the tight heading prior
    // holds it).
    const bool turning_fast = !reference && !st.last_floor_motion.accepted &&
                              options.tracking.max_turn_rate_radps > 0 &&
                              std::abs(odom_angular_radps) > options.tracking.max_turn_rate_radps;
    // An obstacle at the bumper, or one the robot waits for (most often a person, in no map,
    // filling the view): no match, its feet would pull it. Turning in place in front of an
    // obstacle closer than tracking.min_front_clearance_m (off by default): no match either.
    // Driving on, the match stays: passing a jamb is where it keeps the robot off the walls.
    const bool at_bumper =
        blocked || (have_safety && safety.front_clearance_m < options.safety.stop_distance_m);
    const bool turning_in_place = std::abs(odom_linear_mps) < 0.05;
    const double min_clearance = options.tracking.min_front_clearance_m;
    const bool turning_near = min_clearance > 0 && turning_in_place && have_safety &&
                              safety.front_clearance_m < min_clearance;
    const bool obstacle_ahead = at_bumper || turning_near;
    const bool track = options.tracking.enabled && (st.localized || track_local) && !turning_fast &&
                       !obstacle_ahead;
    const bool walls = options.wall_heading.enabled && st.localized &&
                       (!reference || options.wall_heading.with_reference_map);
    if (!track && !walls) return;
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<Point2> points = tracker.FootPoints(last_mask, integrator);
    if (track && st.localized) {
      const bool recover = reference || options.tracking.recover_without_reference;
      const TrackResult r =
          tracker.Match(points, st.T_map_base, live, reference ? &*reference : nullptr,
                        st.last_floor_motion.accepted, recover);
      st.last_track = r;
      ++st.timings.track_matches;
      if (r.accepted) {
        ++st.timings.track_accepted;
        large_corrections = 0;
        CorrectMapPose(r.T_map_base);
      } else if (recover && AgreeingLargeCorrection(r)) {
        ++st.timings.track_accepted;
        CorrectMapPose(r.proposed);
      }
    } else if (track) {
      const TrackResult r =
          tracker.Match(points, T_local_odom * st.T_odom_base, local, nullptr,
                        st.last_floor_motion.accepted, options.tracking.recover_without_reference);
      st.last_track = r;
      ++st.timings.track_matches;
      if (r.accepted) {
        ++st.timings.track_accepted;
        T_local_odom = r.T_map_base * Inverse(st.T_odom_base);
      }
    }
    if (walls) {
      const WallHeadingResult w = wall_heading.Observe(points, st.T_map_base);
      st.last_wall_heading = w;
      if (w.correction_rad != 0.0) {
        ++st.timings.wall_heading_corrections;
        Pose2 corrected = st.T_map_base;
        corrected.yaw_rad = NormalizeAngle(corrected.yaw_rad + w.correction_rad);
        CorrectMapPose(corrected);
      }
    }
    st.timings.track_ms = detail::MsSince(t0);
  }

  // A correction refused as too large, proposed by tracking.large_correction_frames frames in a
  // row that agree with each other: true (and the count restarts). Any other outcome restarts
  // the count.
  bool AgreeingLargeCorrection(const TrackResult& r) {
    const TrackingOptions& o = options.tracking;
    if (o.large_correction_frames <= 0 || std::string_view(r.reason) != kCorrectionTooLarge) {
      large_corrections = 0;
      return false;
    }
    // The correction in base_link (r.T_map_base is the prediction when refused).
    const Pose2 correction = Inverse(r.T_map_base) * r.proposed;
    const bool agrees =
        large_corrections > 0 &&
        Distance(correction.translation(), last_large_correction.translation()) <=
            o.large_agree_m &&
        std::abs(AngleDifference(correction.yaw_rad, last_large_correction.yaw_rad)) <=
            o.large_agree_yaw_rad;
    large_corrections = agrees ? large_corrections + 1 : 1;
    last_large_correction = correction;
    if (large_corrections < o.large_correction_frames) return false;
    large_corrections = 0;
    return true;
  }

  // Floor odometry (FloorOdometryOptions): the motion since the previous frame measured on the
  // floor texture replaces the odometry's. Applied as a correction on the right of the current
  // pose, so that a relocalization or SetPose between the frames stays as it is.
  // `facing_obstacle` (FacingObstacle): the patch may hold the obstacle, seen as floor. Only the
  // rotation is then taken: the image motion of a turn does not depend on the depth of what is
  // seen, that of a translation does (measured in the acceptance runs: in turns spent facing an
  // obstacle the rotation measured still cuts the heading error odometry makes by a third,
  // while translations measured backing along a wall at a glancing angle had put the estimate
  // 0.64 m behind the robot after 1.3 m).
  void MeasureFloorMotion(bool facing_obstacle) {
    if (!options.floor_odometry.enabled) return;
    const auto t0 = std::chrono::steady_clock::now();
    const Pose2 odometry_prev_cur = Inverse(floor_odometry_prev_odom) * st.T_odom_base;
    floor_odometry_prev_odom = st.T_odom_base;
    FloorMotion m = floor_odometry.Observe(last_frame, last_mask, odometry_prev_cur);
    if (facing_obstacle) {
      m.T_prev_cur.x = odometry_prev_cur.x;
      m.T_prev_cur.y = odometry_prev_cur.y;
    }
    st.last_floor_motion = m;
    st.timings.floor_odometry_ms = detail::MsSince(t0);
    if (!m.accepted) return;
    ++st.timings.floor_odometry_accepted;
    const Pose2 fix = Inverse(odometry_prev_cur) * m.T_prev_cur;
    if (st.localized) {
      CorrectMapPose(st.T_map_base * fix);
    } else {
      T_local_odom = T_local_odom * st.T_odom_base * fix * Inverse(st.T_odom_base);
    }
  }

  // Moves the map->odom correction so that the base stands at T_map_base_new; the local map
  // stays rigid to the map frame.
  void CorrectMapPose(const Pose2& T_map_base_new) {
    const Pose2 T_map_odom = T_map_base_new * Inverse(st.T_odom_base);
    T_local_odom = T_local_odom * Inverse(st.T_map_odom) * T_map_odom;
    st.T_map_odom = T_map_odom;
    st.T_map_base = T_map_base_new;
  }

  void ProcessSonar(const robot::SonarScan& scan) {
    safety = AssessScan(scan, layout, options.safety);
    safety_time = now;
    have_safety = true;
    if (options.safety.echo_memory_s > 0)
      echo_memory.Add(scan, layout, st.T_odom_base, ToSeconds(now));
    if (sonar_votes && st.localized) {
      std::vector<mapping::SonarReading> readings;
      const std::size_t n = std::min(scan.ranges_m.size(), layout.size());
      readings.reserve(n);
      for (std::size_t i = 0; i < n; ++i)
        readings.push_back({layout[i].T_base_sonar, scan.ranges_m[i]});
      if (auto ok = mapping::IntegrateSonar(readings, st.T_map_base, *sonar_votes, live);
          ok && ok->free_cells + ok->occupied_cells > 0)
        ++st.map_version;
    }
  }

  // --- modes ---

  VelocityCommand FollowPath(double dt) {
    const double limit = ForwardSpeedLimit(safety.front_clearance_m, st.command.linear_mps,
                                           options.follower.max_linear_mps, options.safety);
    const FollowerOutput out =
        follower.Step(st.T_map_base, dt, st.command, options.safety.enabled ? limit : 1e9);
    // Progress bookkeeping.
    if (best_remaining == detail::kInf) {
      best_remaining = out.remaining_m;
    } else if (out.remaining_m < best_remaining - options.recovery.stuck_progress_m) {
      consecutive_recoveries = 0;
      best_remaining = out.remaining_m;
      progress_time = now;
      progress_position = st.T_map_base.translation();
    }
    if (out.cross_track_m > options.replanning.off_path_m) replan_requested = true;
    if (out.done) OnPathDone();
    return out.command;
  }

  void OnPathDone() {
    follower.Clear();
    st.path = {};
    if (st.mode == Mode::kExplore && !explore_paper) {
      if (st.goal) visited_frontiers.push_back(*st.goal);
      st.goal.reset();
      replan_requested = true;
      return;
    }
    st.mode = Mode::kReached;
    SetStatus(st.mode == Mode::kReached && explore_paper ? "reached the exploration goal"
                                                         : "goal reached");
  }

  // A plan failed: decide between retry, recovery and giving up.
  void OnPlanFailure(const Error& error) {
    if (st.mode == Mode::kExplore && explore_paper &&
        (error.code == ErrorCode::kNoPath || error.code == ErrorCode::kGoalBlocked)) {
      st.mode = Mode::kReached;
      follower.Clear();
      st.path = {};
      SetStatus("exploration complete: every route to the unreachable goal is ruled out");
      return;
    }
    ++plan_failures;
    last_failure = now;
    follower.Clear();
    st.path = {};
    if (plan_failures >= options.replanning.max_plan_failures) {
      Fail(std::string(ToString(error.code)) + ": " + error.message);
      return;
    }
    // No route at all: the map may hold false obstacles (a person seen in a door, a jamb mapped
    // too wide from afar, a warped wall). After a first look around, forget the weakly seen
    // obstacles away from the robot, then every obstacle beyond a short radius: they are
    // planned as unknown (free) and come back as soon as the camera sees them again.
    // With a reference map, the obstacles forgotten are those where the reference knows free
    // floor (a person, a wall seen a little off); new walls in space the reference never saw
    // are real, and forgetting them would only send the robot back to them.
    // A goal inside obstacles the robot has only seen (a person standing on it, a wall mapped
    // a little off) is treated the same way.
    const bool blocked_route =
        error.code == ErrorCode::kNoPath || error.code == ErrorCode::kGoalBlocked;
    if (blocked_route && st.mode != Mode::kExplore && plan_failures >= 2) {
      const bool last_resort = plan_failures >= 3;
      // The weakest barrier first; when every barrier left was seen again after being
      // forgotten, every obstacle beyond a short radius.
      int forgotten =
          last_resort && options.replanning.forget == "barrier" ? ForgetWeakestBarrier() : 0;
      const bool barrier = forgotten > 0;
      if (!barrier)
        forgotten = ForgetObstacles(
            last_resort ? detail::kForgetAllBeyondM : detail::kForgetWeakBeyondM,
            last_resort ? options.mapping.grid.min_vote - 1 : options.mapping.grid.min_vote / 2);
      sonar_obstacles.clear();
      SetStatus(fmt::format("no path ({}): forgot {} {}obstacle cells{}, replanning", error.message,
                            forgotten,
                            barrier       ? "barrier "
                            : last_resort ? ""
                                          : "weakly seen ",
                            reference ? " on the reference map's free floor" : ""));
      return;
    }
    SetStatus(fmt::format("planning failed ({}), recovering", error.message));
    StartRecovery(error.code == ErrorCode::kStartBlocked ? RecoveryStep::kBackOff
                                                         : RecoveryStep::kLookAround);
  }

  // Live-map obstacle cells farther than beyond_m from the robot with a vote above
  // above_vote (weaker evidence) become unknown; with a reference map, only those on its free
  // cells. Returns how many.
  int ForgetObstacles(double beyond_m, int above_vote) {
    const mapping::CellBounds b = live.KnownBounds();
    const Point2 robot = st.T_map_base.translation();
    const int occupied = options.mapping.grid.occupied_threshold;
    int n = 0;
    for (int y = b.min_y; y < b.max_y; ++y)
      for (int x = b.min_x; x < b.max_x; ++x) {
        const mapping::CellIndex c{x, y};
        const int v = live.VoteAt(c);
        if (v > occupied || v <= above_vote) continue;
        if (Distance(live.CellCenter(c), robot) < beyond_m) continue;
        if (reference && reference->StateAt(live.CellCenter(c)) != mapping::CellState::kFree)
          continue;
        live.SetVote(c, 0);
        ++n;
      }
    if (n > 0) ++st.map_version;
    return n;
  }

  // The obstacle cells of the weakest barrier between the robot and the goal become unknown
  // (WeakestBarrier, at the planner's growth). Cells forgotten before that are obstacles again
  // are kept: the camera saw them twice. With a reference map, its obstacles are kept too.
  // Returns how many were forgotten.
  int ForgetWeakestBarrier() {
    if (!st.goal) return 0;
    const Point2 robot = st.T_map_base.translation();
    const mapping::OccupancyGrid grid = ComposeGrid({robot, *st.goal});
    const mapping::GridGeometry& g = grid.geometry();
    const int occupied = options.mapping.grid.occupied_threshold;
    std::vector<std::uint8_t> evidence(static_cast<std::size_t>(g.width) * g.height, 0);
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x) {
        const Point2 p = g.CellCenter({x, y});
        std::uint8_t& e = evidence[static_cast<std::size_t>(y) * g.width + x];
        if (reference && reference->StateAt(p) == mapping::CellState::kOccupied) {
          e = 255;
          continue;
        }
        const mapping::CellIndex c = live.CellAt(p);
        const int v = live.VoteAt(c);
        if (v > occupied) continue;
        e = forgotten_cells.count(CellKey(c)) ? 255 : static_cast<std::uint8_t>(std::min(-v, 254));
      }
    const double radius = options.robot_width_m / 2 + options.safety_margin_m;
    int n = 0;
    for (const mapping::CellIndex& gc : WeakestBarrier(g, evidence, robot, *st.goal, radius)) {
      const mapping::CellIndex c = live.CellAt(g.CellCenter(gc));
      if (live.VoteAt(c) > occupied) continue;
      live.SetVote(c, 0);
      forgotten_cells.insert(CellKey(c));
      ++n;
    }
    if (n > 0) ++st.map_version;
    return n;
  }
  static std::int64_t CellKey(mapping::CellIndex c) {
    return (static_cast<std::int64_t>(c.y) << 32) ^ static_cast<std::uint32_t>(c.x);
  }

  bool SelectFrontier() {
    if (auto ok = RefreshPlannerMap(); !ok) return false;
    const mapping::OccupancyGrid grid = live.ToOccupancyGrid();
    std::vector<Frontier> frontiers = FindFrontiers(grid, options.explore.min_frontier_cells);
    const Point2 robot = st.T_map_base.translation();
    struct Scored {
      double cost;
      Point2 target;
    };
    std::vector<Scored> scored;
    const planning::CSpaceGrid& cspace = planner.CSpace();
    for (const Frontier& f : frontiers) {
      // The cell nearest the centroid that the robot can stand on.
      double best = detail::kInf;
      std::optional<Point2> target;
      for (Point2 c : f.cells) {
        if (cspace.IsBlocked(c)) continue;
        const double d = SquaredNorm(c - f.centroid);
        if (d < best) {
          best = d;
          target = c;
        }
      }
      if (!target) continue;
      bool visited = false;
      for (Point2 v : visited_frontiers)
        if (Distance(v, *target) < 2.0 * options.explore.frontier_reached_m) visited = true;
      if (visited) continue;
      scored.push_back(
          {Distance(robot, *target) - options.explore.size_weight_m * f.size_cells, *target});
    }
    st.frontiers = static_cast<int>(scored.size());
    std::sort(scored.begin(), scored.end(),
              [](const Scored& a, const Scored& b) { return a.cost < b.cost; });
    int tries = 0;
    for (const Scored& s : scored) {
      if (++tries > 6) break;
      const auto t0 = std::chrono::steady_clock::now();
      auto result = planner.Plan(robot, s.target);
      st.timings.plan_ms += detail::MsSince(t0);
      ++st.timings.plans;
      if (!result) {
        visited_frontiers.push_back(s.target);
        continue;
      }
      st.goal = s.target;
      AdoptPath(*result);
      SetStatus(fmt::format("exploring: frontier at ({:.1f}, {:.1f}), {} left", s.target.x,
                            s.target.y, scored.size()));
      return true;
    }
    return false;
  }

  VelocityCommand NavigateStep(double dt) {
    const auto& ro = options.replanning;
    if (options.goal_timeout_s > 0 && Seconds(now, goal_start) > options.goal_timeout_s) {
      Fail(fmt::format("goal not reached within {:.0f} s", options.goal_timeout_s));
      return {};
    }
    // Exploration by frontiers: pick or re-check the target.
    if (st.mode == Mode::kExplore && !explore_paper) {
      if (options.explore.max_time_s > 0 &&
          Seconds(now, explore_start) > options.explore.max_time_s) {
        st.mode = Mode::kReached;
        follower.Clear();
        st.path = {};
        SetStatus("exploration time limit reached");
        return {};
      }
      const bool recheck =
          Seconds(now, last_frontier_check) >= options.explore.target_check_period_s;
      bool target_stale = false;
      if (st.goal && recheck) {
        // A target that is no longer next to unknown space is done.
        const mapping::CellState s = live.StateAt(*st.goal);
        bool unknown_near = false;
        const double r = options.mapping.grid.resolution_m;
        for (int dy = -1; dy <= 1 && !unknown_near; ++dy)
          for (int dx = -1; dx <= 1 && !unknown_near; ++dx)
            if (live.StateAt(*st.goal + Point2{dx * r, dy * r}) == mapping::CellState::kUnknown)
              unknown_near = true;
        target_stale = s != mapping::CellState::kFree || !unknown_near;
        last_frontier_check = now;
      }
      if (!st.goal || target_stale || (replan_requested && !follower.HasPath())) {
        if (st.goal && target_stale) visited_frontiers.push_back(*st.goal);
        st.goal.reset();
        replan_requested = false;
        if (plan_failures > 0 && Seconds(now, last_failure) < ro.failure_retry_s) return {};
        if (!SelectFrontier()) {
          if (!explore_looked_around && options.recovery.look_around_rad > 0) {
            // Nothing left in view: look around once before calling it complete.
            explore_looked_around = true;
            StartRecovery(RecoveryStep::kLookAround);
            SetStatus("exploring: no frontier in view, looking around");
            return {};
          }
          st.mode = Mode::kReached;
          follower.Clear();
          st.path = {};
          SetStatus("exploration complete: no reachable frontier left");
          return {};
        }
        explore_looked_around = false;
        last_frontier_check = now;
      }
    }

    // Path validity against new votes.
    if (follower.HasPath() && st.map_version != checked_map_version &&
        Seconds(now, last_path_check) >= ro.path_check_period_s) {
      last_path_check = now;
      checked_map_version = st.map_version;
      if (RefreshPlannerMap()) {
        const PathProjection proj =
            ProjectOntoPath(follower.path(), st.T_map_base.translation(), 0);
        std::vector<Point2> rest = {proj.point};
        rest.insert(rest.end(), follower.path().begin() + proj.segment + 1, follower.path().end());
        rest = SkipEscape(rest);
        if (!planner.IsPathFree(planning::Path{rest, PolylineLength(rest)}))
          replan_requested = true;
      }
    }
    // A clearly better path?
    if (follower.HasPath() && !replan_requested &&
        Seconds(now, last_improvement_check) >= ro.improvement_check_period_s) {
      last_improvement_check = now;
      auto result = PlanToGoal();
      if (result) {
        const PathProjection proj = ProjectOntoPath(follower.path(), st.T_map_base.translation());
        const double remaining = RemainingLength(follower.path(), proj) + proj.distance_m;
        if (result->path.length_m < (1.0 - ro.improvement_ratio) * remaining) AdoptPath(*result);
      }
    }
    // Past the narrow place: back to the safety margin (and to squeezing again if needed).
    if (squeezing && Distance(st.T_map_base.translation(), squeeze_start) > ro.squeeze_distance_m) {
      SetSqueeze(false);
      replan_requested = true;
    }
    if (replan_requested || !follower.HasPath()) {
      if (plan_failures > 0 && Seconds(now, last_failure) < ro.failure_retry_s) return {};
      replan_requested = false;
      auto result = PlanToGoal();
      if (!result) {
        OnPlanFailure(result.error());
        return {};
      }
      plan_failures = 0;
      AdoptPath(*result);
      if (st.mode == Mode::kGoTo || st.mode == Mode::kReturnHome) SetDrivingStatus();
    }
    VelocityCommand cmd = FollowPath(dt);
    if (!Moving(st.mode)) return {};
    // Stuck?
    if (Seconds(now, progress_time) > options.recovery.stuck_window_s) {
      SetStatus("no progress: recovering");
      StartRecovery(RecoveryStep::kBackOff);
      return {};
    }
    return cmd;
  }

  // A robot inside the grown zone (next to a wall, or where the planner's escape started it)
  // follows a path whose first few centimetres are blocked in the C-space: that part is not a
  // reason to replan. Returns `path` from its first free point within the planner's escape
  // distance (unchanged when it starts free or never gets free that soon).
  std::vector<Point2> SkipEscape(const std::vector<Point2>& path) const {
    if (path.size() < 2 || !planner.HasMap()) return path;
    const planning::CSpaceGrid& cspace = planner.CSpace();
    if (!cspace.IsBlocked(path[0])) return path;
    const double step = 0.5 * options.mapping.grid.resolution_m;
    double walked = 0.0;
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      const double len = Distance(path[i], path[i + 1]);
      for (double s = step; s <= len + 1e-9; s += step) {
        if (walked + s > options.planning.max_escape_m) return path;
        const Point2 p = path[i] + (s / std::max(len, 1e-9)) * (path[i + 1] - path[i]);
        if (!cspace.IsBlocked(p)) {
          std::vector<Point2> out = {p};
          out.insert(out.end(), path.begin() + static_cast<std::ptrdiff_t>(i) + 1, path.end());
          return out;
        }
      }
      walked += len;
    }
    return path;
  }

  void StartRecovery(RecoveryStep step) {
    if (st.mode != Mode::kRecovering) st.resume_mode = st.mode;
    ++consecutive_recoveries;
    ++st.timings.recoveries;
    if (consecutive_recoveries > options.recovery.max_consecutive) {
      st.mode = st.resume_mode;
      Fail(fmt::format("stuck after {} recoveries", options.recovery.max_consecutive));
      return;
    }
    st.mode = Mode::kRecovering;
    recovery_step = step;
    recovery_step_start = now;
    recovery_start_odom = st.T_odom_base;
    recovery_turned = 0.0;
    recovery_back_off_only = false;
  }

  void EndRecovery() {
    st.mode = st.resume_mode;
    replan_requested = true;
    ResetProgress();
    follower.Clear();
    st.path = {};
  }

  VelocityCommand RecoveryStepCommand() {
    const auto& o = options.recovery;
    const double elapsed = Seconds(now, recovery_step_start);
    if (recovery_step == RecoveryStep::kBackOff) {
      const double moved =
          Distance(st.T_odom_base.translation(), recovery_start_odom.translation());
      const bool rear_blocked =
          have_safety && safety.rear_clearance_m <= options.safety.stop_distance_m * 0.5;
      const VelocityCommand back{-o.back_off_mps, 0.0};
      if (FollowedByAMover()) return {};
      if (moved >= o.back_off_m || elapsed > o.step_timeout_s || rear_blocked ||
          o.back_off_m <= 0 || GuardBlocks(back)) {
        if (recovery_back_off_only) {
          EndRecovery();
          return {};
        }
        recovery_step = RecoveryStep::kLookAround;
        recovery_step_start = now;
        recovery_turned = 0.0;
        return {};
      }
      SetStatus("recovering: backing off");
      return back;
    }
    if (recovery_turned >= o.look_around_rad || elapsed > o.step_timeout_s) {
      EndRecovery();
      return {};
    }
    SetStatus("recovering: looking around");
    return {0.0, o.look_around_radps};
  }

  // --- localization (navigator_localization.cc) ---

  void ApplyCorrection(const Pose2& T_map_odom);

  // The local map placed at a candidate pose, checked cell by cell against the reference map,
  // independently of the matcher's wall segments: local floor must not land inside reference
  // obstacles, local obstacles must land near reference obstacles, and a good part of the local
  // map must land where the reference knows anything at all.
  struct Consistency {
    double overlap = 0.0;  // fraction of local known cells on known reference cells
    double free = 0.0;     // local free cells not inside a reference obstacle
    double walls = 0.0;    // local obstacle cells within 0.15 m of a reference obstacle
    bool Passes() const { return overlap >= 0.45 && free >= 0.95 && walls >= 0.65; }
  };

  Consistency CheckConsistency(const mapping::OccupancyGrid& local_grid,
                               const Pose2& T_map_local) const;

  // One global match of the local map with global_matcher. Its candidates are re-ranked by
  // score times their CheckConsistency overlap (the robot stands where the reference knows the
  // world); the best that passes the check with global_min_overlap must beat every other
  // candidate the check does not rule out by global_min_confidence, and be confirmed by the
  // next attempt before it is applied. True when localized.
  bool LocalizeAttempt();

  // Where to look next when the matches at this spot failed: the direction (odom frame) with
  // the longest run of free space in the local map for the robot's whole width, preferring
  // ends away from the spots already turned at; the distance to drive (<= global_move_m).
  std::optional<std::pair<double, double>> ChooseLocalizeMove() const;

  // The kidnapped robot's local-map procedure: turn a full circle in place (the local map then
  // holds everything in view), then match every global_attempt_period_s while it keeps turning;
  // after global_spot_attempts failed matches it turns toward free space of its local map,
  // drives there (at most global_move_m, sonar permitting) and turns a full circle again. The
  // local map keeps everything seen since the kidnapping. kFailed after global_timeout_s.
  VelocityCommand LocalizeStep();

  Expected<localization::LocalizationResult> MatchLocal(bool global);
  // The kidnapped robot's match with global_matcher.
  Expected<localization::LocalizationResult> MatchGlobal();

  void TrackStep();

  // --- the cycle ---

  VelocityCommand Update(const SensorInputs& in) {
    const auto t_start = std::chrono::steady_clock::now();
    now = in.now;
    double dt = have_time ? std::clamp(Seconds(now, last_time), 0.0, 1.0) : 0.0;
    have_time = true;
    last_time = now;
    ++st.timings.cycles;

    if (!IsFinite(in.odometry.T_odom_base)) {
      SetStatus("odometry is not finite: stopped");
      st.command = {};
      return {};
    }
    // Odometry.
    const Pose2 odom = in.odometry.T_odom_base;
    if (have_odom) {
      const double d = Distance(odom.translation(), last_odom_pose.translation());
      st.distance_driven_m += d;
      local_travel += d;
      const double turn = std::abs(AngleDifference(odom.yaw_rad, last_odom_pose.yaw_rad));
      recovery_turned += turn;
      localize_turned += turn;
      localize_moved += d;
    }
    const bool first_odometry = !have_odom;
    have_odom = true;
    last_odom_pose = odom;
    st.T_odom_base = odom;
    odom_angular_radps = in.odometry.angular_radps;
    odom_linear_mps = in.odometry.linear_mps;
    if (pending_pose) {
      st.T_map_odom = *pending_pose * Inverse(odom);
      pending_pose.reset();
    }
    st.T_map_base = st.T_map_odom * st.T_odom_base;
    if (first_odometry && !home_set) st.home = st.T_map_base.translation();
    RecordTrajectory();

    if (in.sonar) ProcessSonar(*in.sonar);
    if (have_safety && Seconds(now, safety_time) > options.safety.max_scan_age_s) {
      safety = {};
      have_safety = false;
    }
    if (in.frame) ProcessFrame(*in.frame);
    if (st.localized) ReleaseTransientObstacles();
    TrackStep();

    VelocityCommand cmd;
    switch (st.mode) {
      case Mode::kGoTo:
      case Mode::kExplore:
      case Mode::kReturnHome:
        cmd = NavigateStep(dt);
        break;
      case Mode::kRecovering:
        cmd = RecoveryStepCommand();
        break;
      case Mode::kLocalizing:
        cmd = LocalizeStep();
        break;
      case Mode::kIdle:
      case Mode::kPaused:
      case Mode::kReached:
      case Mode::kFailed:
        break;
    }

    RecordFrontEcho();
    const bool giving_way = GivingWay();
    if (giving_way) cmd = {};
    cmd = GuardSweep(cmd);
    // Sonar safety, last word before the wheels.
    const SafetyFilterResult filtered =
        FilterCommand(cmd, safety, in.odometry.linear_mps, options.safety);
    st.front_blocked = filtered.front_blocked;
    st.front_clearance_m = safety.front_clearance_m;
    const bool wants_forward = cmd.linear_mps > 0.0 || follower.HasPath();
    if (giving_way) {
      last_front_blocked = now;
    } else if (Moving(st.mode) && filtered.front_blocked && wants_forward) {
      last_front_blocked = now;
      const bool waited = blocked && Seconds(now, blocked_since) > options.safety.blocked_wait_s;
      if (!blocked) {
        blocked = true;
        blocked_since = now;
        marks_while_blocked = 0;
        ++st.timings.sonar_stops;
      } else if (waited && st.mode != Mode::kRecovering && MayGiveWay()) {
        GiveWay();  // GivingWay() holds the robot from the next cycle on
      } else if (waited) {
        // The obstacle stays: mark it and switch paths; if marking changes nothing (the echo
        // is an obstacle the map already has, seen at a cone edge) or the robot is still
        // blocked after that, back off and replan from there.
        const bool marked = marks_while_blocked == 0 && MarkSonarObstacles();
        ++marks_while_blocked;
        blocked_since = now;  // another step after another wait
        if (!marked && st.mode != Mode::kRecovering) {
          SetStatus("still blocked: backing off");
          BackOffAndReplan();
          blocked = false;
        }
      }
      // (A recovery or a failure just started keeps its own status.)
      if (Moving(st.mode) && !st.status_text.starts_with("stopped") && !give_way_until)
        SetStatus(fmt::format("stopped: obstacle {:.2f} m ahead", safety.front_clearance_m));
    } else if (!filtered.front_blocked && Seconds(now, last_front_blocked) > 1.0) {
      // Clear for a second (sonar noise around the stop distance does not restart the wait).
      blocked = false;
      gave_way = false;
    }
    cmd = filtered.command;
    if (Stalled()) cmd = {};
    if (!std::isfinite(cmd.linear_mps) || !std::isfinite(cmd.angular_radps)) cmd = {};
    st.command = cmd;
    st.timings.cycle_ms = detail::MsSince(t_start);
    return cmd;
  }

  // --- giving way to a mover (SafetyOptions::give_way_s) ---

  // Keeps the front echoes of the last mover_window_s: the odometry pose and the clearance.
  // Only while the base is nearly still or creeping (an escape move, a back-off): a scan is a
  // little older than the odometry, and at cruise speed or in a fast turn that lag alone moves
  // a wall's echo by several centimetres.
  void RecordFrontEcho() {
    const SafetyOptions& so = options.safety;
    while (!front_echoes.empty() && Seconds(now, front_echoes.front().time) > so.mover_window_s)
      front_echoes.pop_front();
    constexpr double kCreepMps = 0.15, kCreepRadps = 0.3;
    if (!have_safety || !(safety.front_clearance_m <= so.slow_distance_m)) return;
    if (std::abs(odom_linear_mps) > kCreepMps || std::abs(odom_angular_radps) > kCreepRadps) return;
    front_echoes.push_back({now, st.T_odom_base, safety.front_clearance_m});
  }

  // True when the nearest echo ahead has come more than mover_shift_m towards the robot's rear
  // along the heading within the window: a person walking in, or following the robot as it
  // backs away (a wall the robot backs away from stays put). Only echoes taken at nearly the
  // same heading are compared, so that a turn sweeping the beams along a wall is not motion.
  bool MoverAhead() const {
    constexpr double kSameHeadingRad = 0.05;
    if (front_echoes.size() < 2) return false;
    const FrontEcho& latest = front_echoes.back();
    const double c = std::cos(latest.T_odom_base.yaw_rad), s = std::sin(latest.T_odom_base.yaw_rad);
    auto along = [&](const FrontEcho& e) {
      const Point2 p = e.T_odom_base.translation();
      return c * p.x + s * p.y + e.clearance_m;
    };
    for (const FrontEcho& e : front_echoes) {
      const double turned = AngleDifference(e.T_odom_base.yaw_rad, latest.T_odom_base.yaw_rad);
      if (std::abs(turned) > kSameHeadingRad) continue;
      if (along(e) - along(latest) > options.safety.mover_shift_m) return true;
    }
    return false;
  }

  // During a back-off: what stood ahead follows the robot back. Ends the recovery and gives
  // way instead (backing further only draws the person after the robot).
  bool FollowedByAMover() {
    if (!have_safety || !(safety.front_clearance_m <= options.safety.stop_distance_m) ||
        !MayGiveWay())
      return false;
    EndRecovery();
    if (!Moving(st.mode)) return false;
    GiveWay();
    return true;
  }

  // A mover ahead that the robot has not given way to yet. Once a block: again only after the
  // front has been clear for a second or a wait ended with it clear.
  bool MayGiveWay() const { return !gave_way && options.safety.give_way_s > 0 && MoverAhead(); }

  // Starts standing still (GivingWay() holds the robot until the wait ends).
  void GiveWay() {
    gave_way = true;
    give_way_until = now + FromSeconds(options.safety.give_way_s);
    ++st.timings.give_ways;
    SetStatus(fmt::format("giving way: something moves {:.2f} m ahead", safety.front_clearance_m));
  }

  // True while the robot gives way; ends when the time is up, the front clears or the mode
  // changes, and then restarts the block's wait (the mark and the back-off come after it).
  bool GivingWay() {
    if (!give_way_until) return false;
    const bool clear = !have_safety || safety.front_clearance_m > options.safety.stop_distance_m;
    if (now >= *give_way_until || clear || !Moving(st.mode) || st.mode == Mode::kRecovering) {
      give_way_until.reset();
      // What moved has moved off: a new block is a new reason to give way.
      if (clear) gave_way = false;
      blocked_since = now;
      ResetProgress();
      if (st.mode == Mode::kGoTo || st.mode == Mode::kReturnHome) SetDrivingStatus();
      return false;
    }
    ResetProgress();  // waiting for a person is not being stuck
    return true;
  }

  // True when the last command drove forward and the wheels have not moved for
  // safety.stall_time_s: the body touches what the sonar misses. Marks the bumper's width just
  // ahead (the sweep guard and the planner keep off it) and backs off.
  bool Stalled() {
    const double limit = options.safety.stall_time_s;
    const bool pushing = limit > 0 && Moving(st.mode) && st.mode != Mode::kRecovering &&
                         st.command.linear_mps > 0.1 && std::abs(odom_linear_mps) < 0.02;
    if (!pushing) {
      stall_since.reset();
      return false;
    }
    if (!stall_since) stall_since = now;
    if (Seconds(now, *stall_since) < limit) return false;
    stall_since.reset();
    const SafetyOptions& so = options.safety;
    const double x = so.robot_front_m + 0.03, h = so.robot_half_width_m;
    MarkForPlanning({{x, -h}, {x, -h / 2}, {x, 0.0}, {x, h / 2}, {x, h}});
    ++st.timings.stalls;
    SetStatus("stalled: something the sonar does not see touches the front, backing off");
    BackOffAndReplan();
    return true;
  }

  // Obstacle points (base_link) into the planning map for replanning.sonar_obstacle_lifetime_s,
  // and a replan.
  void MarkForPlanning(const std::vector<Point2>& points_base) {
    const Timestamp expires = now + FromSeconds(options.replanning.sonar_obstacle_lifetime_s);
    for (Point2 p_base : points_base) sonar_obstacles.push_back({st.T_map_base * p_base, expires});
    ++st.map_version;
    replan_requested = true;
  }

  // A back-off, then a replan from there (no look-around).
  void BackOffAndReplan() {
    StartRecovery(RecoveryStep::kBackOff);
    recovery_back_off_only = true;
  }

  // True when something was marked: the beam centres ahead. When only a cone edge blocks and
  // a back-off has not helped already (no progress since), the edge's points: the echo lies
  // somewhere on that arc, and without a mark every new plan leads into it again (measured at
  // Intel: four back-offs in the same spot, then "stuck"). Not at the first block: a person's
  // edge echoes, marked, close the corridor behind them for the marks' lifetime.
  bool MarkSonarObstacles() {
    const bool use_edges = safety.front_obstacles_base.empty() && consecutive_recoveries > 0;
    const std::vector<Point2>& points =
        use_edges ? safety.front_edge_obstacles_base : safety.front_obstacles_base;
    if (points.empty()) return false;
    MarkForPlanning(points);
    ++st.timings.sonar_obstacles;
    SetStatus("obstacle stays: marked into the map, replanning");
    return true;
  }

  // --- sweep guard ---

  // Obstacle points near the robot (base_link): sonar echoes, the live map's obstacle cells
  // and the sonar marks.
  std::vector<Point2> SweepPoints() const {
    const SafetyOptions& so = options.safety;
    std::vector<Point2> points;
    if (so.echo_memory_s > 0)
      echo_memory.AppendNear(st.T_odom_base, ToSeconds(now), points);
    else if (have_safety)
      points = safety.near_points_base;
    if (!st.localized) return points;
    const Pose2 inv = Inverse(st.T_map_base);
    const Point2 c = st.T_map_base.translation();
    const double r = so.sweep_range_m;
    const mapping::CellIndex lo = live.CellAt(c - Point2{r, r});
    const mapping::CellIndex hi = live.CellAt(c + Point2{r, r});
    for (int y = lo.y; y <= hi.y; ++y)
      for (int x = lo.x; x <= hi.x; ++x) {
        const mapping::CellIndex cell{x, y};
        if (live.StateAt(cell) != mapping::CellState::kOccupied) continue;
        const Point2 p = inv * live.CellCenter(cell);
        if (Norm(p) <= r) points.push_back(p);
      }
    for (const SonarObstacle& o : sonar_obstacles) {
      const Point2 p = inv * o.p_map;
      if (Norm(p) <= r) points.push_back(p);
    }
    return points;
  }

  bool GuardBlocks(const VelocityCommand& cmd) const {
    if (!options.safety.enabled || !options.safety.sweep_guard) return false;
    return SweepCollides(cmd, SweepPoints(), options.safety);
  }

  // The command the wheels get instead of one whose swept footprint would hit an obstacle: for
  // an arc, the turn in place; for a turn in place, a small move forward (the rear corner
  // hits) or back (a front corner hits) that frees the turn, else the opposite turn (kept for a
  // few seconds); else a stop. Commands that sweep clear pass unchanged.
  VelocityCommand GuardSweep(const VelocityCommand& cmd) {
    const SafetyOptions& so = options.safety;
    if (!so.enabled || !so.sweep_guard) return cmd;
    if (cmd.linear_mps == 0.0 && cmd.angular_radps == 0.0) return cmd;
    const std::vector<Point2> points = SweepPoints();
    auto clear = [&](const VelocityCommand& c) { return !SweepCollides(c, points, so); };
    const double w = cmd.angular_radps;
    const bool pure_turn = std::abs(cmd.linear_mps) < 1e-9;
    if (pure_turn && guard_turn && now < guard_turn_until &&
        std::signbit(guard_turn->angular_radps) != std::signbit(w) && clear(*guard_turn))
      return *guard_turn;
    const std::optional<Point2> hit = SweepHit(cmd, points, so);
    if (!hit) return cmd;
    std::vector<VelocityCommand> candidates;
    if (!pure_turn && w != 0.0) candidates.push_back({0.0, w});
    if (w != 0.0) {
      const VelocityCommand forward{so.escape_mps, 0.0}, backward{-so.escape_mps, 0.0};
      const bool front_free = !have_safety || safety.front_clearance_m > so.stop_distance_m;
      const bool rear_free = !have_safety || safety.rear_clearance_m > 0.5 * so.stop_distance_m;
      if (hit->x < 0.0) {
        if (front_free) candidates.push_back(forward);
        if (rear_free) candidates.push_back(backward);
      } else {
        if (rear_free) candidates.push_back(backward);
        if (front_free) candidates.push_back(forward);
      }
      candidates.push_back({0.0, -w});
    }
    for (const VelocityCommand& c : candidates) {
      if (!clear(c)) continue;
      if (c.linear_mps == 0.0 && std::signbit(c.angular_radps) != std::signbit(w)) {
        guard_turn = c;
        guard_turn_until = now + FromSeconds(3.0);
      }
      return c;
    }
    return {};
  }

  void RecordTrajectory() {
    if (st.trajectory.empty() ||
        Distance(st.trajectory.back().translation(), st.T_map_base.translation()) >=
            options.trajectory_spacing_m ||
        std::abs(AngleDifference(st.T_map_base.yaw_rad, trajectory_last_yaw)) > 0.2) {
      st.trajectory.push_back(st.T_map_base);
      trajectory_last_yaw = st.T_map_base.yaw_rad;
    }
  }
};

}  // namespace floornav::nav
