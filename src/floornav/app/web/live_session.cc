#include "floornav/app/web/live_session.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "floornav/mapping/map_io.h"
#include "floornav/robot/robot_model.h"
#include "floornav/sim/camera_model.h"

namespace floornav::app::web {
namespace {

// The view the map is served in: the world's bounds at the map's resolution, so the page's
// frame stays put while the map grows.
mapping::GridGeometry ViewGeometry(const sim::World& world, double resolution_m) {
  mapping::GridGeometry g;
  g.resolution_m = resolution_m;
  g.origin = world.bounds_min;
  g.width = std::max(
      1, static_cast<int>(std::ceil((world.bounds_max.x - world.bounds_min.x) / resolution_m)));
  g.height = std::max(
      1, static_cast<int>(std::ceil((world.bounds_max.y - world.bounds_min.y) / resolution_m)));
  return g;
}

mapping::OccupancyGrid Resample(const mapping::OccupancyGrid& source,
                                const mapping::GridGeometry& view) {
  mapping::OccupancyGrid out(view, mapping::CellState::kUnknown);
  if (source.width() == 0 || source.height() == 0) return out;
  for (int y = 0; y < view.height; ++y) {
    for (int x = 0; x < view.width; ++x) {
      out.set(x, y, source.StateAt(view.CellCenter({x, y})));
    }
  }
  return out;
}

}  // namespace

Expected<void> Validate(const LiveSessionOptions& o) {
  if (!(o.control_rate_hz > 0 && o.control_rate_hz <= 100)) {
    return MakeError(ErrorCode::kInvalidArgument, "control_rate_hz must be in (0, 100], got {}",
                     o.control_rate_hz);
  }
  if (!(o.camera_rate_hz > 0 && o.camera_rate_hz <= o.control_rate_hz)) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "camera_rate_hz must be in (0, control_rate_hz], got {}", o.camera_rate_hz);
  }
  if (!(o.time_scale > 0 && o.time_scale <= 20)) {
    return MakeError(ErrorCode::kInvalidArgument, "time_scale must be in (0, 20], got {}",
                     o.time_scale);
  }
  return {};
}

Expected<std::unique_ptr<LiveSession>> LiveSession::CreateSimulated(
    sim::World world, sim::SimulatorOptions sim_options, nav::NavigatorOptions nav_options,
    LiveSessionOptions options, std::optional<mapping::OccupancyGrid> reference) {
  if (auto ok = Validate(options); !ok) return tl::unexpected(ok.error());
  if (auto ok = sim::Validate(world); !ok) return tl::unexpected(ok.error());
  if (auto ok = sim::Validate(sim_options); !ok) return tl::unexpected(ok.error());
  if (auto ok = nav::Validate(nav_options); !ok) return tl::unexpected(ok.error());
  const mapping::GridGeometry view = ViewGeometry(world, nav_options.mapping.grid.resolution_m);
  auto simulator = std::make_unique<sim::Simulator>(std::move(world), sim_options);
  auto navigator = std::make_unique<nav::Navigator>(simulator->TrueCamera(), nav_options,
                                                    simulator->SonarLayout());
  if (reference) navigator->SetReferenceMap(std::move(*reference));
  // The navigator starts where the robot is (the operator placed it there).
  navigator->SetPose(simulator->TruePose());
  return std::unique_ptr<LiveSession>(
      new LiveSession(std::move(simulator), std::move(navigator), options, view));
}

LiveSession::LiveSession(std::unique_ptr<sim::Simulator> sim,
                         std::unique_ptr<nav::Navigator> navigator, LiveSessionOptions options,
                         mapping::GridGeometry view)
    : options_(options), view_(view), sim_(std::move(sim)), navigator_(std::move(navigator)) {
  rate_window_start_ = std::chrono::steady_clock::now();
  std::lock_guard lock(nav_mutex_);
  const auto& sonar = sim_->options().sonar;
  snapshot_.sonar_beam_width_rad = sonar.beam_width_rad;
  snapshot_.sonar_max_range_m = sonar.max_range_m;
  const auto& drive = sim_->options().drive;
  snapshot_.robot_radius_m = robot::BoundingRadiusM(
      {drive.footprint_front_m, drive.footprint_rear_m, drive.footprint_half_width_m});
  PublishLocked(false);
}

LiveSession::~LiveSession() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void LiveSession::Start() {
  if (thread_.joinable()) return;
  thread_ = std::thread([this] {
    const double dt_wall = 1.0 / (options_.control_rate_hz * options_.time_scale);
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(dt_wall));
    auto next = std::chrono::steady_clock::now();
    while (!stop_) {
      {
        std::lock_guard lock(nav_mutex_);
        CycleLocked();
      }
      next += period;
      const auto now = std::chrono::steady_clock::now();
      // Behind by more than a second (a slow machine): drop the debt instead of racing.
      if (now - next > std::chrono::seconds(1)) next = now;
      std::this_thread::sleep_until(next);
    }
  });
}

void LiveSession::RunCycles(int cycles) {
  FLOORNAV_CHECK(!thread_.joinable());
  for (int i = 0; i < cycles; ++i) {
    std::lock_guard lock(nav_mutex_);
    CycleLocked();
  }
}

void LiveSession::CycleLocked() {
  const double dt_s = 1.0 / options_.control_rate_hz;
  sim_->Step(FromSeconds(dt_s));
  nav::SensorInputs inputs;
  inputs.now = sim_->Now();
  auto odometry = sim_->ReadOdometry();
  if (odometry) inputs.odometry = *odometry;
  auto sonar = sim_->ReadSonar();
  if (sonar) {
    inputs.sonar = *sonar;
    last_sonar_ = *sonar;
  }
  bool new_frame = false;
  if (sim_->TimeS() + 1e-9 >= next_frame_s_) {
    next_frame_s_ = sim_->TimeS() + 1.0 / options_.camera_rate_hz;
    auto frame = sim_->Capture();
    if (frame) {
      inputs.frame = std::move(*frame);
      new_frame = true;
    }
  }
  if (!odometry) {
    (void)sim_->Stop();
  } else {
    const nav::VelocityCommand command = navigator_->Update(inputs);
    (void)sim_->SetVelocity(command.linear_mps, command.angular_radps);
  }
  PublishLocked(new_frame);
  if (observer_) observer_(CycleView{*navigator_, *sim_, last_sonar_, new_frame});
}

void LiveSession::SetCycleObserver(std::function<void(const CycleView&)> observer) {
  FLOORNAV_CHECK(!thread_.joinable());
  std::lock_guard lock(nav_mutex_);
  observer_ = std::move(observer);
}

void LiveSession::PublishLocked(bool new_frame) {
  const nav::NavigatorState state = navigator_->State();
  cv::Mat camera, mask;
  if (new_frame) {
    camera = navigator_->LastFrame().clone();
    const cv::Mat& raw = navigator_->LastMask();
    if (!raw.empty()) {
      cv::Mat gray;
      if (raw.channels() == 1) {
        gray = raw;
      } else {
        cv::cvtColor(raw, gray, cv::COLOR_BGR2GRAY);
      }
      cv::compare(gray, 0, mask, cv::CMP_GT);  // any non-zero value is floor: 255
    }
  }
  std::lock_guard lock(snapshot_mutex_);
  SessionSnapshot& s = snapshot_;
  ++s.sequence;
  s.time_s = sim_->TimeS();
  s.mode = std::string(nav::ToString(state.mode));
  s.status_text = state.status_text;
  s.T_map_base = state.T_map_base;
  s.true_pose = sim_->TruePose();
  s.goal = state.goal;
  s.path = state.path.waypoints;
  if (!s.path.empty() && (state.mode == nav::Mode::kGoTo || state.mode == nav::Mode::kExplore ||
                          state.mode == nav::Mode::kReturnHome)) {
    // Draw the path from the robot, not from where it was planned.
    s.path.front() = state.T_map_base.translation();
  }
  s.trajectory.clear();
  const std::size_t stride =
      std::max<std::size_t>(1, state.trajectory.size() / options_.max_trajectory_points + 1);
  for (std::size_t i = 0; i < state.trajectory.size(); i += stride) {
    s.trajectory.push_back(state.trajectory[i].translation());
  }
  s.trajectory.push_back(state.T_map_base.translation());
  s.linear_mps = sim_->TrueLinearMps();
  s.angular_radps = sim_->TrueAngularRadps();
  s.localization_confidence = state.localization_confidence;
  s.localized = state.localized;
  s.exploration = state.exploration;
  s.has_reference_map = navigator_->HasReferenceMap();
  s.sonar.clear();
  if (last_sonar_) {
    const auto& layout = sim_->SonarLayout();
    for (std::size_t i = 0; i < layout.size() && i < last_sonar_->ranges_m.size(); ++i) {
      s.sonar.push_back({layout[i].T_base_sonar, last_sonar_->ranges_m[i]});
    }
    s.sonar_beam_width_rad = last_sonar_->beam_width_rad;
    s.sonar_max_range_m = last_sonar_->max_range_m;
  }
  s.map_version = state.map_version + 1;  // 0 means "no map" to the page
  if (new_frame) {
    ++s.image_version;
    camera_ = std::move(camera);
    mask_ = std::move(mask);
    ++rate_frames_;
  }
  ++rate_cycles_;
  const auto now = std::chrono::steady_clock::now();
  const double window_s = std::chrono::duration<double>(now - rate_window_start_).count();
  if (window_s >= 1.0) {
    s.cycle_hz = rate_cycles_ / window_s;
    s.camera_hz = rate_frames_ / window_s;
    rate_cycles_ = 0;
    rate_frames_ = 0;
    rate_window_start_ = now;
  }
  updated_.notify_all();
}

SessionSnapshot LiveSession::Snapshot() const {
  std::lock_guard lock(snapshot_mutex_);
  return snapshot_;
}

bool LiveSession::WaitForUpdate(std::uint64_t after_sequence, Duration timeout) const {
  std::unique_lock lock(snapshot_mutex_);
  return updated_.wait_for(lock, timeout, [&] { return snapshot_.sequence > after_sequence; });
}

mapping::OccupancyGrid LiveSession::MapOnViewLocked() const {
  return Resample(navigator_->MapSnapshot(), view_);
}

Expected<MapLayer> LiveSession::Map(Layer layer) const {
  std::uint64_t version = 0;
  {
    std::lock_guard lock(snapshot_mutex_);
    version = snapshot_.map_version;
    auto& cache = layer == Layer::kGrown ? grown_cache_ : map_cache_;
    if (cache && cache->version == version) return *cache;
  }
  MapLayer out{version, {}};
  {
    std::lock_guard lock(nav_mutex_);
    out.grid = MapOnViewLocked();
    if (layer == Layer::kGrown) {
      const auto& planner = navigator_->Planner();
      if (!planner.HasMap()) {
        return MakeError(ErrorCode::kUnsupported,
                         "no grown obstacles yet: the planner has not planned a path");
      }
      const auto& cspace = planner.CSpace();
      for (int y = 0; y < view_.height; ++y) {
        for (int x = 0; x < view_.width; ++x) {
          const Point2 p = view_.CellCenter({x, y});
          const auto c = cspace.geometry.WorldToCell(p);
          if (c && cspace.blocked.at<std::uint8_t>(c->y, c->x) != 0) {
            out.grid.set(x, y, mapping::CellState::kOccupied);
          }
        }
      }
    }
  }
  std::lock_guard lock(snapshot_mutex_);
  (layer == Layer::kGrown ? grown_cache_ : map_cache_) = out;
  return out;
}

cv::Mat LiveSession::CameraImage() const {
  std::lock_guard lock(snapshot_mutex_);
  return camera_;  // never written in place: a new Mat replaces it
}

cv::Mat LiveSession::FloorMask() const {
  std::lock_guard lock(snapshot_mutex_);
  return mask_;
}

Expected<GoalAnswer> LiveSession::SetGoal(Point2 goal_map) {
  std::lock_guard lock(nav_mutex_);
  auto result = navigator_->SetGoal(goal_map);
  PublishLocked(false);
  if (!result) return tl::unexpected(result.error());
  return GoalAnswer{result->path.waypoints, result->path.length_m};
}

Expected<void> LiveSession::Explore() {
  std::lock_guard lock(nav_mutex_);
  navigator_->Explore();
  PublishLocked(false);
  return {};
}

Expected<void> LiveSession::Stop() {
  std::lock_guard lock(nav_mutex_);
  navigator_->Pause();
  (void)sim_->Stop();
  PublishLocked(false);
  return {};
}

Expected<void> LiveSession::Resume() {
  std::lock_guard lock(nav_mutex_);
  if (navigator_->State().mode != nav::Mode::kPaused) {
    return MakeError(ErrorCode::kUnsupported, "nothing to resume: the navigator is not paused");
  }
  navigator_->Resume();
  PublishLocked(false);
  return {};
}

Expected<void> LiveSession::ReturnHome() {
  std::lock_guard lock(nav_mutex_);
  navigator_->ReturnHome();
  PublishLocked(false);
  return {};
}

Expected<void> LiveSession::Relocalize() {
  std::lock_guard lock(nav_mutex_);
  if (!navigator_->HasReferenceMap()) {
    return MakeError(ErrorCode::kUnsupported,
                     "no reference map to relocalize against (start serve with --reference-map)");
  }
  auto result = navigator_->Relocalize();
  PublishLocked(false);
  if (!result) return tl::unexpected(result.error());
  if (result->status != localization::LocalizationResult::kLocalized) {
    return MakeError(ErrorCode::kNotLocalized, "relocalization found no confident pose: {}",
                     result->reason);
  }
  return {};
}

Expected<void> LiveSession::SetPose(Pose2 T_map_base) {
  if (!IsFinite(T_map_base)) return MakeError(ErrorCode::kInvalidArgument, "pose not finite");
  std::lock_guard lock(nav_mutex_);
  navigator_->SetPose(T_map_base);
  PublishLocked(false);
  return {};
}

Expected<void> LiveSession::SaveMap(const std::string& yaml_path) {
  mapping::OccupancyGrid grid;
  {
    std::lock_guard lock(nav_mutex_);
    grid = navigator_->MapSnapshot();
  }
  if (grid.width() == 0 || grid.height() == 0) {
    return MakeError(ErrorCode::kUnsupported, "the map is still empty: nothing to save");
  }
  return mapping::SaveRosMap(grid, yaml_path);
}

}  // namespace floornav::app::web
