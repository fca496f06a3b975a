// The navigator's public calls: goals, modes, the reference map, the pose. The cycle is in
// navigator_cycle.cc, planning and driving in navigator_drive.cc.
#include "floornav/nav/navigator.h"

#include <cmath>
#include <utility>

#include "floornav/core/check.h"
#include "floornav/nav/internal/navigator_impl.h"

namespace floornav::nav {

namespace {

// The planner's options for the navigator's robot (robot_width_m, safety_margin_m and
// unknown_cost from the navigator's tuning; unknown space planned as free).
planning::PlannerOptions NavPlannerOptions(const NavigatorOptions& o) {
  planning::PlannerOptions p = o.planning;
  p.robot_width_m = o.robot_width_m;
  p.safety_margin_m = o.safety_margin_m;
  p.unknown = "free";
  p.unknown_cost = o.unknown_cost;
  return p;
}

// The front clearance below which the segmentation's floor reference (vision::
// FloorReferenceTopRow, in the patch's centre column) holds whatever the sonar sees ahead:
// how far that row reaches on the floor, less base_link to the bumper. Infinity when the row
// sees above the horizon; 0 (never) when the frame is too small for the segmentation, which
// then refuses every frame anyway. `vision`: resolved.
double ReferenceClearanceM(const camera::FloorCamera& camera,
                           const vision::SegmentationOptions& vision, double robot_front_m) {
  const auto v = vision::FloorReferenceTopRow({camera.width_px, camera.height_px}, vision);
  if (!v) return 0.0;
  const double u = vision.patch_center_x_frac * camera.width_px;
  const std::optional<Point2> p = camera::PixelToBase(camera, Point2{u, *v});
  return p ? p->x - robot_front_m : std::numeric_limits<double>::infinity();
}

// The sonar votes the live map takes: all of them with mapping.use_sonar, else free space only
// with sonar_clearing (no echo arcs, stopping sonar_clearing_gap_m short of the echo), else
// none.
std::optional<mapping::SonarVoteOptions> LiveSonarVotes(const NavigatorOptions& o) {
  if (o.mapping.use_sonar) return o.mapping.sonar;
  if (!o.sonar_clearing) return std::nullopt;
  mapping::SonarVoteOptions clearing = o.mapping.sonar;
  clearing.vote_echo = false;
  clearing.free_gap_m = o.sonar_clearing_gap_m;
  return clearing;
}

// The live maps' frame pipeline: the navigator's segmentation, frame and grid options, the
// sonar votes of LiveSonarVotes from the transducers of `layout`.
mapping::FramePipelineSetup LivePipelineSetup(const camera::FloorCamera& camera,
                                              const NavigatorOptions& o,
                                              const std::vector<robot::SonarTransducer>& layout) {
  mapping::FramePipelineSetup setup;
  setup.camera = camera;
  setup.segmentation = o.vision;
  setup.frame = o.mapping.frame;
  setup.resolution_m = o.mapping.grid.resolution_m;
  setup.sonar = LiveSonarVotes(o);
  setup.sonar_poses.reserve(layout.size());
  for (const robot::SonarTransducer& t : layout) setup.sonar_poses.push_back(t.T_base_sonar);
  return setup;
}

}  // namespace

Navigator::Impl::Impl(camera::FloorCamera cam, NavigatorOptions opts,
                      const std::vector<robot::SonarTransducer>& sonar_layout)
    : camera(std::move(cam)),
      options(std::move(opts)),
      pipeline(LivePipelineSetup(camera, options, sonar_layout)),
      live(options.mapping.grid, options.replanning),
      route(NavPlannerOptions(options), options.safety_margin_m, options.replanning,
            options.mapping.grid.resolution_m),
      follower(options.follower),
      corrector(camera, options.tracking, options.wall_heading, options.floor_odometry,
                options.gyro),
      governor(options.safety, sonar_layout),
      explorer(options.explore),
      recovery(options.recovery),
      relocalizer(options.relocalization, options.localization, options.mapping.grid,
                  options.safety, options.robot_width_m, options.safety_margin_m, sonar_layout),
      reference_clearance_m(
          ReferenceClearanceM(camera, pipeline.segmentation(), options.safety.robot_front_m)) {
  explorer.SetFootprint(CameraFootprint(camera, options.mapping.frame.min_range_m,
                                        options.mapping.frame.max_range_m));
}

NavigatorState Navigator::Impl::Published() const {
  NavigatorState s = st;
  s.T_map_odom = pose.T_map_odom;
  s.T_map_base = pose.T_map_base;
  s.T_odom_base = pose.T_odom_base;
  s.last_track = corrector.last_track();
  s.last_wall_heading = corrector.last_wall_heading();
  s.last_floor_motion = corrector.last_floor_motion();
  return s;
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
  m.st.exploration.reset();
  m.explorer.StopPaper();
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
  const bool paper = m.options.explore.strategy == "paper" || paper_goal.has_value();
  m.explorer.Start(paper, m.now);
  m.st.exploration.reset();
  m.st.goal_yaw_rad.reset();
  if (paper) {
    m.st.goal = m.explorer.PaperGoal(m.pose.T_map_base, paper_goal);
  } else {
    m.st.goal.reset();
  }
  if (m.st.mode == Mode::kLocalizing) {
    m.st.resume_mode = Mode::kExplore;
    return;
  }
  m.StartGoal(Mode::kExplore);
  m.SetStatus(paper ? "exploring toward an unreachable goal" : "exploring frontiers");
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
  m.recovery.RestartStep(m.now);
  m.replan_requested = m.Moving(m.st.mode);
  m.SetStatus("resumed");
}

void Navigator::ReturnHome() {
  Impl& m = *impl_;
  m.st.goal = m.st.home;
  m.st.goal_yaw_rad.reset();
  m.st.exploration.reset();
  m.explorer.StopPaper();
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
  m.route.SetHasReference(true);
  m.relocalizer.SetReference(std::move(reference), m.now);
  m.pose.T_local_odom = {};
  ++m.st.map_version;
}

bool Navigator::HasReferenceMap() const { return impl_->reference() != nullptr; }

Expected<localization::LocalizationResult> Navigator::Relocalize() {
  Impl& m = *impl_;
  auto result = m.relocalizer.MatchGlobally(m.st.timings.localize_ms);
  if (result && result->status == localization::LocalizationResult::kLocalized) {
    m.ApplyCorrection({result->T_global_local * m.pose.T_local_odom, result->confidence});
    m.st.localized = true;
    m.replan_requested = m.follower.HasPath();
  }
  return result;
}

bool Navigator::LocalizeGlobally() {
  Impl& m = *impl_;
  if (!m.reference()) return false;
  m.StartLocalizing(std::nullopt);
  return true;
}

bool Navigator::RelocalizeFromEstimate() {
  Impl& m = *impl_;
  if (!m.reference()) return false;
  m.StartLocalizing(EstimatePrior{m.pose.T_map_odom, m.st.distance_driven_m - m.fix_distance_m});
  return true;
}

void Navigator::Impl::StartLocalizing(std::optional<EstimatePrior> prior) {
  if (st.mode != Mode::kLocalizing) {
    st.resume_mode =
        (st.mode == Mode::kPaused || st.mode == Mode::kRecovering) ? Mode::kIdle : st.mode;
    if (st.resume_mode == Mode::kReached || st.resume_mode == Mode::kFailed)
      st.resume_mode = Mode::kIdle;
  }
  st.mode = Mode::kLocalizing;
  st.localized = false;
  st.localization_confidence = 0.0;
  live.Clear();
  pose.T_local_odom = {};
  follower.Clear();
  st.path = {};
  governor.ForgetEchoes();  // the robot was carried: odometry no longer knows where they are
  relocalizer.StartGlobal(now, prior);
  estimate_prior = prior;
  // Odometry keeps its frame: the local map is built in odom, T_map_odom is unknown.
  pose.T_map_odom = {};
  pose.T_map_base = pose.T_odom_base;
  ++st.map_version;
  SetStatus("localizing: building a local map");
}

void Navigator::SetPose(const Pose2& T_map_base) {
  Impl& m = *impl_;
  if (!IsFinite(T_map_base)) return;
  if (!m.have_odom) {
    m.pending_pose = T_map_base;
  } else {
    m.pose.T_map_odom = T_map_base * Inverse(m.pose.T_odom_base);
    m.pose.T_map_base = T_map_base;
  }
  m.st.home = T_map_base.translation();
  m.home_set = true;
  m.fix_distance_m = m.st.distance_driven_m;
  m.governor.ForgetEchoes();  // a pose set from outside may follow a carry
  m.st.localized = true;
  m.replan_requested = m.follower.HasPath();
}

VelocityCommand Navigator::Update(const SensorInputs& inputs) { return impl_->Update(inputs); }

NavigatorState Navigator::State() const { return impl_->Published(); }
const mapping::VoteGrid& Navigator::Map() const { return impl_->live.votes(); }
mapping::OccupancyGrid Navigator::MapSnapshot() const {
  return impl_->live.Snapshot(impl_->reference());
}
const planning::VisibilityPlanner& Navigator::Planner() const { return impl_->route.planner(); }
const cv::Mat& Navigator::LastMask() const { return impl_->last_mask; }
const cv::Mat& Navigator::LastFrame() const { return impl_->last_frame; }
const NavigatorOptions& Navigator::options() const { return impl_->options; }
const camera::FloorCamera& Navigator::camera() const { return impl_->camera; }

}  // namespace floornav::nav
