#include "floornav/nav/navigator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "floornav/core/check.h"
#include "floornav/mapping/sonar_votes.h"
#include "floornav/nav/grid_tools.h"
#include "floornav/nav/internal/navigator_impl.h"

namespace floornav::nav {

namespace {

Expected<void> Positive(double v, const char* name) {
  if (!(v > 0) || !std::isfinite(v)) return MakeError(ErrorCode::kConfig, "{} must be > 0", name);
  return {};
}
Expected<void> NonNegative(double v, const char* name) {
  if (!(v >= 0) || !std::isfinite(v)) return MakeError(ErrorCode::kConfig, "{} must be >= 0", name);
  return {};
}

#define FLOORNAV_NAV_TRY(expr)               \
  do {                                       \
    if (auto ok_ = (expr); !ok_) return ok_; \
  } while (false)

#define FLOORNAV_NAV_TRY_SECTION(expr, section)              \
  do {                                                       \
    if (auto ok_ = (expr); !ok_) {                           \
      return tl::unexpected(Annotate(ok_.error(), section)); \
    }                                                        \
  } while (false)

}  // namespace

Expected<void> Validate(const ReplanOptions& o) {
  FLOORNAV_NAV_TRY(Positive(o.path_check_period_s, "path_check_period_s"));
  FLOORNAV_NAV_TRY(Positive(o.off_path_m, "off_path_m"));
  FLOORNAV_NAV_TRY(Positive(o.improvement_check_period_s, "improvement_check_period_s"));
  if (!(o.improvement_ratio >= 0 && o.improvement_ratio < 1))
    return MakeError(ErrorCode::kConfig, "improvement_ratio must lie in [0, 1)");
  FLOORNAV_NAV_TRY(NonNegative(o.planning_pad_m, "planning_pad_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.sonar_obstacle_lifetime_s, "sonar_obstacle_lifetime_s"));
  FLOORNAV_NAV_TRY(NonNegative(o.transient_obstacle_s, "transient_obstacle_s"));
  FLOORNAV_NAV_TRY(NonNegative(o.failure_retry_s, "failure_retry_s"));
  if (o.max_plan_failures < 1)
    return MakeError(ErrorCode::kConfig, "max_plan_failures must be >= 1");
  FLOORNAV_NAV_TRY(NonNegative(o.goal_shift_m, "goal_shift_m"));
  if (!std::isfinite(o.squeeze_margin_m))
    return MakeError(ErrorCode::kConfig, "squeeze_margin_m must be finite (negative: never)");
  if (!std::isfinite(o.live_squeeze_margin_m))
    return MakeError(ErrorCode::kConfig, "live_squeeze_margin_m must be finite (negative: never)");
  FLOORNAV_NAV_TRY(Positive(o.squeeze_distance_m, "squeeze_distance_m"));
  if (o.forget != "barrier" && o.forget != "all")
    return MakeError(ErrorCode::kConfig, "forget must be barrier or all, got '{}'", o.forget);
  return {};
}

Expected<void> Validate(const RecoveryOptions& o) {
  FLOORNAV_NAV_TRY(Positive(o.stuck_window_s, "stuck_window_s"));
  FLOORNAV_NAV_TRY(Positive(o.stuck_progress_m, "stuck_progress_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.back_off_m, "back_off_m"));
  FLOORNAV_NAV_TRY(Positive(o.back_off_mps, "back_off_mps"));
  FLOORNAV_NAV_TRY(NonNegative(o.look_around_rad, "look_around_rad"));
  FLOORNAV_NAV_TRY(Positive(o.look_around_radps, "look_around_radps"));
  FLOORNAV_NAV_TRY(Positive(o.step_timeout_s, "step_timeout_s"));
  if (o.max_consecutive < 1) return MakeError(ErrorCode::kConfig, "max_consecutive must be >= 1");
  return {};
}

Expected<void> Validate(const RelocalizationOptions& o) {
  FLOORNAV_NAV_TRY(Positive(o.period_s, "period_s"));
  FLOORNAV_NAV_TRY(Positive(o.local_map_travel_m, "local_map_travel_m"));
  FLOORNAV_NAV_TRY(Positive(o.search_radius_m, "search_radius_m"));
  FLOORNAV_NAV_TRY(Positive(o.search_yaw_rad, "search_yaw_rad"));
  FLOORNAV_NAV_TRY(NonNegative(o.min_confidence, "min_confidence"));
  FLOORNAV_NAV_TRY(Positive(o.max_correction_m, "max_correction_m"));
  FLOORNAV_NAV_TRY(Positive(o.global_turn_radps, "global_turn_radps"));
  FLOORNAV_NAV_TRY(Positive(o.global_attempt_period_s, "global_attempt_period_s"));
  FLOORNAV_NAV_TRY(NonNegative(o.global_min_confidence, "global_min_confidence"));
  if (o.global_confirmations < 1)
    return MakeError(ErrorCode::kConfig, "global_confirmations must be >= 1");
  if (o.global_spot_attempts < 1)
    return MakeError(ErrorCode::kConfig, "global_spot_attempts must be >= 1");
  FLOORNAV_NAV_TRY(NonNegative(o.global_move_m, "global_move_m"));
  FLOORNAV_NAV_TRY(Positive(o.global_timeout_s, "global_timeout_s"));
  return {};
}

Expected<void> Validate(const ExploreOptions& o) {
  if (o.strategy != "frontier" && o.strategy != "paper")
    return MakeError(ErrorCode::kConfig, "strategy must be 'frontier' or 'paper', got '{}'",
                     o.strategy);
  if (o.min_frontier_cells < 1)
    return MakeError(ErrorCode::kConfig, "min_frontier_cells must be >= 1");
  FLOORNAV_NAV_TRY(Positive(o.frontier_reached_m, "frontier_reached_m"));
  FLOORNAV_NAV_TRY(Positive(o.target_check_period_s, "target_check_period_s"));
  FLOORNAV_NAV_TRY(NonNegative(o.size_weight_m, "size_weight_m"));
  FLOORNAV_NAV_TRY(Positive(o.paper_goal_distance_m, "paper_goal_distance_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.max_time_s, "max_time_s"));
  return {};
}

Expected<void> Validate(const NavigatorTuning& o) {
  FLOORNAV_NAV_TRY(Positive(o.robot_width_m, "robot_width_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.safety_margin_m, "safety_margin_m"));
  if (!(o.unknown_cost >= 1.0 && std::isfinite(o.unknown_cost)))
    return MakeError(ErrorCode::kConfig, "unknown_cost must be >= 1 (got {})", o.unknown_cost);
  FLOORNAV_NAV_TRY_SECTION(Validate(o.follower), "follower");
  FLOORNAV_NAV_TRY_SECTION(Validate(o.safety), "safety");
  FLOORNAV_NAV_TRY_SECTION(Validate(o.replanning), "replanning");
  FLOORNAV_NAV_TRY_SECTION(Validate(o.recovery), "recovery");
  FLOORNAV_NAV_TRY_SECTION(Validate(o.relocalization), "relocalization");
  FLOORNAV_NAV_TRY_SECTION(Validate(o.explore), "explore");
  FLOORNAV_NAV_TRY(Validate(o.tracking));
  FLOORNAV_NAV_TRY(Validate(o.wall_heading));
  FLOORNAV_NAV_TRY(Validate(o.floor_odometry));
  FLOORNAV_NAV_TRY(NonNegative(o.frame_min_period_s, "frame_min_period_s"));
  FLOORNAV_NAV_TRY(NonNegative(o.sonar_clearing_gap_m, "sonar_clearing_gap_m"));
  FLOORNAV_NAV_TRY(Positive(o.trajectory_spacing_m, "trajectory_spacing_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.goal_timeout_s, "goal_timeout_s"));
  return {};
}

Expected<void> Validate(const NavigatorOptions& o) {
  FLOORNAV_NAV_TRY(Validate(static_cast<const NavigatorTuning&>(o)));
  FLOORNAV_NAV_TRY_SECTION(vision::Validate(o.vision), "vision");
  FLOORNAV_NAV_TRY_SECTION(mapping::Validate(o.mapping.grid), "mapping.grid");
  FLOORNAV_NAV_TRY_SECTION(mapping::Validate(o.mapping.frame), "mapping.frame");
  FLOORNAV_NAV_TRY_SECTION(mapping::Validate(o.mapping.sonar), "mapping.sonar");
  FLOORNAV_NAV_TRY_SECTION(planning::Validate(o.planning), "planning");
  FLOORNAV_NAV_TRY_SECTION(localization::Validate(o.localization), "localization");
  return {};
}

NavigatorOptions MakeNavigatorOptions(const NavigatorTuning& nav,
                                      const vision::SegmentationOptions& vision,
                                      const mapping::MappingOptions& mapping,
                                      const planning::PlannerOptions& planning,
                                      const localization::LocalizerOptions& localization) {
  NavigatorOptions o;
  static_cast<NavigatorTuning&>(o) = nav;
  o.vision = vision;
  o.mapping = mapping;
  o.planning = planning;
  o.localization = localization;
  return o;
}

Navigator::Navigator(camera::FloorCamera camera, NavigatorOptions options,
                     const std::vector<robot::SonarTransducer>& sonar_layout) {
  FLOORNAV_CHECK_MSG(Validate(options).has_value(), "invalid NavigatorOptions");
  impl_ = std::make_unique<Impl>(std::move(camera), std::move(options), sonar_layout);
  impl_->SetStatus("idle");
}

Navigator::~Navigator() = default;
Navigator::Navigator(Navigator&&) noexcept = default;
Navigator& Navigator::operator=(Navigator&&) noexcept = default;

Expected<planning::PlanResult> Navigator::SetGoal(Point2 goal_map,
                                                  std::optional<double> goal_yaw_rad) {
  Impl& m = *impl_;
  if (!IsFinite(goal_map) || (goal_yaw_rad && !std::isfinite(*goal_yaw_rad)))
    return MakeError(ErrorCode::kInvalidArgument, "goal ({}, {}) is not finite", goal_map.x,
                     goal_map.y);
  m.st.goal = goal_map;
  m.st.goal_yaw_rad = goal_yaw_rad;
  m.explore_paper = false;
  if (m.st.mode == Mode::kLocalizing) {
    m.st.resume_mode = Mode::kGoTo;
    m.SetStatus("goal kept until the robot is localized");
    return planning::PlanResult{};
  }
  m.StartGoal(Mode::kGoTo);
  auto result = m.PlanToGoal();
  if (!result) {
    m.Fail(std::string(ToString(result.error().code)) + ": " + result.error().message);
    return result;
  }
  m.replan_requested = false;
  m.AdoptPath(*result);
  m.SetDrivingStatus();
  return result;
}

void Navigator::Explore(std::optional<Point2> paper_goal) {
  Impl& m = *impl_;
  m.explore_paper = m.options.explore.strategy == "paper" || paper_goal.has_value();
  m.visited_frontiers.clear();
  m.explore_start = m.now;
  m.explore_looked_around = false;
  m.st.goal_yaw_rad.reset();
  if (m.explore_paper) {
    const Pose2& p = m.st.T_map_base;
    m.paper_goal = paper_goal.value_or(p * Point2{m.options.explore.paper_goal_distance_m, 0.0});
    m.st.goal = m.paper_goal;
  } else {
    m.st.goal.reset();
  }
  if (m.st.mode == Mode::kLocalizing) {
    m.st.resume_mode = Mode::kExplore;
    return;
  }
  m.StartGoal(Mode::kExplore);
  m.SetStatus(m.explore_paper ? "exploring toward an unreachable goal" : "exploring frontiers");
}

void Navigator::Pause() {
  Impl& m = *impl_;
  if (m.st.mode == Mode::kPaused) return;
  m.paused_from = m.st.mode;
  m.st.mode = Mode::kPaused;
  m.SetStatus("paused");
}

void Navigator::Resume() {
  Impl& m = *impl_;
  if (m.st.mode != Mode::kPaused) return;
  m.st.mode = m.paused_from;
  m.ResetProgress();
  m.recovery_step_start = m.now;
  m.replan_requested = m.Moving(m.st.mode);
  m.SetStatus("resumed");
}

void Navigator::ReturnHome() {
  Impl& m = *impl_;
  m.st.goal = m.st.home;
  m.st.goal_yaw_rad.reset();
  m.explore_paper = false;
  if (m.st.mode == Mode::kLocalizing) {
    m.st.resume_mode = Mode::kReturnHome;
    return;
  }
  m.StartGoal(Mode::kReturnHome);
  m.SetStatus("returning home");
}

void Navigator::Cancel() {
  Impl& m = *impl_;
  m.st.mode = Mode::kIdle;
  m.st.goal.reset();
  m.follower.Clear();
  m.st.path = {};
  m.SetStatus("idle");
}

void Navigator::SetReferenceMap(mapping::OccupancyGrid reference) {
  Impl& m = *impl_;
  m.SetSqueeze(false);
  m.spare_planner.reset();  // its margin depends on whether a reference map is given
  m.matcher = std::make_unique<localization::MapMatcher>(reference, m.options.localization);
  m.reference = std::move(reference);
  m.local = mapping::VoteGrid(m.options.mapping.grid);
  m.local_travel = 0.0;
  m.T_local_odom = {};
  m.last_track = m.now;
  ++m.st.map_version;
}

bool Navigator::HasReferenceMap() const { return impl_->reference.has_value(); }

Expected<localization::LocalizationResult> Navigator::Relocalize() {
  Impl& m = *impl_;
  auto result = m.MatchLocal(/*global=*/true);
  if (result && result->status == localization::LocalizationResult::kLocalized) {
    m.ApplyCorrection(result->T_global_local * m.T_local_odom);
    m.st.localization_confidence = result->confidence;
    m.st.localized = true;
    m.replan_requested = m.follower.HasPath();
  }
  return result;
}

bool Navigator::LocalizeGlobally() {
  Impl& m = *impl_;
  if (!m.reference) return false;
  if (m.st.mode != Mode::kLocalizing) {
    m.st.resume_mode =
        (m.st.mode == Mode::kPaused || m.st.mode == Mode::kRecovering) ? Mode::kIdle : m.st.mode;
    if (m.st.resume_mode == Mode::kReached || m.st.resume_mode == Mode::kFailed)
      m.st.resume_mode = Mode::kIdle;
  }
  m.st.mode = Mode::kLocalizing;
  m.st.localized = false;
  m.st.localization_confidence = 0.0;
  m.live = mapping::VoteGrid(m.options.mapping.grid);
  m.transient_cells.clear();
  m.local = mapping::VoteGrid(m.options.mapping.grid);
  m.local_travel = 0.0;
  m.T_local_odom = {};
  m.follower.Clear();
  m.st.path = {};
  m.sonar_obstacles.clear();
  m.echo_memory.Clear();  // the robot was carried: odometry no longer knows where they are
  m.localize_phase = Impl::LocalizePhase::kTurn;
  m.localize_start = m.now;
  m.last_localize_attempt = m.now;
  m.localize_turned = 0.0;
  m.localize_attempts_here = 0;
  m.localize_spots.clear();
  m.last_localize_reason.clear();
  m.confirmations = 0;
  // Odometry keeps its frame: the local map is built in odom, T_map_odom is unknown.
  m.st.T_map_odom = {};
  m.st.T_map_base = m.st.T_odom_base;
  ++m.st.map_version;
  m.SetStatus("localizing: building a local map");
  return true;
}

void Navigator::SetPose(const Pose2& T_map_base) {
  Impl& m = *impl_;
  if (!IsFinite(T_map_base)) return;
  if (!m.have_odom) {
    m.pending_pose = T_map_base;
  } else {
    m.st.T_map_odom = T_map_base * Inverse(m.st.T_odom_base);
    m.st.T_map_base = T_map_base;
  }
  m.st.home = T_map_base.translation();
  m.home_set = true;
  m.echo_memory.Clear();  // a pose set from outside may follow a carry
  m.st.localized = true;
  m.replan_requested = m.follower.HasPath();
}

VelocityCommand Navigator::Update(const SensorInputs& inputs) { return impl_->Update(inputs); }

NavigatorState Navigator::State() const { return impl_->st; }
const mapping::VoteGrid& Navigator::Map() const { return impl_->live; }
mapping::OccupancyGrid Navigator::MapSnapshot() const {
  Impl& m = *impl_;
  const mapping::OccupancyGrid live_grid = m.live.ToOccupancyGrid();
  return ComposePlanningGrid(m.reference ? &*m.reference : nullptr, live_grid, {}, {}, 0.0,
                             m.options.mapping.grid.resolution_m);
}
const planning::VisibilityPlanner& Navigator::Planner() const { return impl_->planner; }
const cv::Mat& Navigator::LastMask() const { return impl_->last_mask; }
const cv::Mat& Navigator::LastFrame() const { return impl_->last_frame; }
const NavigatorOptions& Navigator::options() const { return impl_->options; }
const camera::FloorCamera& Navigator::camera() const { return impl_->camera; }

}  // namespace floornav::nav
