#include "floornav/app/web/fake_session.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "floornav/mapping/map_io.h"
#include "floornav/nav/explorer.h"

namespace floornav::app::web {
namespace {

constexpr double kSpeedMps = 0.4;
constexpr double kResolutionM = 0.05;
constexpr double kRobotRadiusM = 0.25;

mapping::OccupancyGrid MakeRoom() {
  mapping::GridGeometry g;
  g.width = 200;
  g.height = 160;
  g.resolution_m = kResolutionM;
  g.origin = {-1.0, -1.0};
  mapping::OccupancyGrid grid(g, mapping::CellState::kFree);
  for (int x = 0; x < g.width; ++x) {
    for (int y = 0; y < g.height; ++y) {
      const bool border = x < 4 || y < 4 || x >= g.width - 4 || y >= g.height - 4;
      // An inner wall at x = 5 m from y = -1 m to y = 4 m.
      const bool inner = x >= 120 && x < 124 && y < 100;
      // The right quarter stays unknown, as if not seen yet.
      const bool unknown = x >= 160 && !border;
      grid.set(x, y,
               border || inner ? mapping::CellState::kOccupied
               : unknown       ? mapping::CellState::kUnknown
                               : mapping::CellState::kFree);
    }
  }
  return grid;
}

mapping::OccupancyGrid Grow(const mapping::OccupancyGrid& grid, double radius_m) {
  const int r = static_cast<int>(std::ceil(radius_m / grid.resolution_m()));
  mapping::OccupancyGrid out = grid;
  for (int y = 0; y < grid.height(); ++y) {
    for (int x = 0; x < grid.width(); ++x) {
      if (grid.at(x, y) != mapping::CellState::kOccupied) continue;
      for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          const mapping::CellIndex c{x + dx, y + dy};
          if (dx * dx + dy * dy <= r * r && grid.geometry().Contains(c)) {
            out.set(c, mapping::CellState::kOccupied);
          }
        }
      }
    }
  }
  return out;
}

// The scripted exploration's picture: an open frontier 2 m ahead of `robot` that the view from
// the robot's place looks at, and a given-up one behind it.
std::shared_ptr<const nav::ExplorePicture> ScriptedExploration(const Pose2& robot) {
  auto pic = std::make_shared<nav::ExplorePicture>();
  const auto strip = [&](double ahead, nav::FrontierFate fate) {
    nav::PictureFrontier f;
    for (int k = -4; k <= 4; ++k) f.cells.push_back(robot * Point2{ahead, 0.05 * k});
    f.centroid = robot * Point2{ahead, 0.0};
    f.size_cells = static_cast<int>(f.cells.size());
    f.fate = fate;
    return f;
  };
  pic->frontiers = {strip(2.0, nav::FrontierFate::kOpen), strip(-2.0, nav::FrontierFate::kDropped)};
  pic->frontiers_total = 2;
  pic->view = nav::ExploreView{robot, 1.5, 0.0, 1.5};
  pic->view_frontier = 0;
  pic->view_outline = {robot * Point2{3.0, 1.0}, robot * Point2{3.0, -1.0},
                       robot * Point2{0.6, -0.3}, robot * Point2{0.6, 0.3}};
  return pic;
}

}  // namespace

FakeSession::FakeSession() : map_(MakeRoom()), grown_(Grow(map_, kRobotRadiusM)) {
  snapshot_.mode = "idle";
  snapshot_.status_text = "waiting for a goal";
  snapshot_.T_map_base = {1.0, 1.0, 0.0};
  snapshot_.true_pose = snapshot_.T_map_base;
  snapshot_.localization_confidence = 1.0;
  snapshot_.has_reference_map = true;
  snapshot_.robot_radius_m = kRobotRadiusM;
  snapshot_.map_version = 1;
  for (int i = 0; i < 8; ++i) {
    const double a = DegToRad(-90.0 + i * (180.0 / 7.0));
    snapshot_.sonar.push_back({{0.2 * std::cos(a), 0.2 * std::sin(a), a}, 2.0});
  }
  home_ = snapshot_.T_map_base;
  camera_ = cv::Mat(120, 160, CV_8UC3, cv::Scalar(90, 110, 130));
  cv::rectangle(camera_, {0, 60}, {159, 119}, cv::Scalar(60, 140, 60), cv::FILLED);
  mask_ = cv::Mat(120, 160, CV_8UC1, cv::Scalar(0));
  cv::rectangle(mask_, {0, 60}, {159, 119}, cv::Scalar(255), cv::FILLED);
  PublishLocked();
}

FakeSession::~FakeSession() {
  stop_thread_ = true;
  if (thread_.joinable()) thread_.join();
}

void FakeSession::StartRealTime(double rate_hz) {
  FLOORNAV_CHECK(!thread_.joinable());
  thread_ = std::thread([this, rate_hz] {
    const auto period = std::chrono::duration<double>(1.0 / rate_hz);
    auto next = std::chrono::steady_clock::now();
    while (!stop_thread_) {
      Tick(1.0 / rate_hz);
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      std::this_thread::sleep_until(next);
    }
  });
}

void FakeSession::Tick(double dt_s) {
  std::lock_guard lock(mutex_);
  snapshot_.time_s += dt_s;
  Pose2& pose = snapshot_.T_map_base;
  snapshot_.linear_mps = 0.0;
  if (snapshot_.goal && !paused_) {
    const Point2 to_goal = *snapshot_.goal - pose.translation();
    const double d = Norm(to_goal);
    if (d < 0.05) {
      snapshot_.goal.reset();
      snapshot_.path.clear();
      snapshot_.mode = "idle";
      snapshot_.status_text = "goal reached";
    } else {
      const double step = std::min(d, kSpeedMps * dt_s);
      pose.yaw_rad = std::atan2(to_goal.y, to_goal.x);
      pose.x += step * std::cos(pose.yaw_rad);
      pose.y += step * std::sin(pose.yaw_rad);
      snapshot_.linear_mps = step / dt_s;
      snapshot_.path = {pose.translation(), *snapshot_.goal};
      snapshot_.trajectory.push_back(pose.translation());
    }
  }
  snapshot_.true_pose = pose;
  PublishLocked();
}

void FakeSession::PublishLocked() {
  ++snapshot_.sequence;
  ++snapshot_.image_version;
  snapshot_.cycle_hz = 20.0;
  snapshot_.camera_hz = 20.0;
  updated_.notify_all();
}

std::vector<std::string> FakeSession::Calls() const {
  std::lock_guard lock(mutex_);
  return calls_;
}

SessionSnapshot FakeSession::Snapshot() const {
  std::lock_guard lock(mutex_);
  return snapshot_;
}

bool FakeSession::WaitForUpdate(std::uint64_t after_sequence, Duration timeout) const {
  std::unique_lock lock(mutex_);
  return updated_.wait_for(lock, timeout, [&] { return snapshot_.sequence > after_sequence; });
}

Expected<MapLayer> FakeSession::Map(Layer layer) const {
  std::lock_guard lock(mutex_);
  return MapLayer{snapshot_.map_version, layer == Layer::kGrown ? grown_ : map_};
}

cv::Mat FakeSession::CameraImage() const {
  std::lock_guard lock(mutex_);
  return camera_.clone();
}

cv::Mat FakeSession::FloorMask() const {
  std::lock_guard lock(mutex_);
  return mask_.clone();
}

Expected<GoalAnswer> FakeSession::SetGoal(Point2 goal_map) {
  std::lock_guard lock(mutex_);
  calls_.push_back("goal");
  const auto cell = grown_.geometry().WorldToCell(goal_map);
  if (!cell) {
    return MakeError(ErrorCode::kOutOfMap, "goal ({:.2f}, {:.2f}) lies outside the map", goal_map.x,
                     goal_map.y);
  }
  if (grown_.at(*cell) == mapping::CellState::kOccupied) {
    return MakeError(ErrorCode::kGoalBlocked, "goal ({:.2f}, {:.2f}) lies inside a grown obstacle",
                     goal_map.x, goal_map.y);
  }
  snapshot_.goal = goal_map;
  snapshot_.exploration.reset();
  snapshot_.mode = "goto";
  snapshot_.status_text = "driving to the goal";
  paused_ = false;
  snapshot_.path = {snapshot_.T_map_base.translation(), goal_map};
  PublishLocked();
  return GoalAnswer{snapshot_.path, Distance(snapshot_.path[0], goal_map)};
}

Expected<void> FakeSession::Explore() {
  std::lock_guard lock(mutex_);
  calls_.push_back("explore");
  snapshot_.mode = "explore";
  snapshot_.exploration = ScriptedExploration(snapshot_.T_map_base);
  PublishLocked();
  return {};
}

Expected<void> FakeSession::Stop() {
  std::lock_guard lock(mutex_);
  calls_.push_back("stop");
  paused_ = true;
  snapshot_.mode = "paused";
  PublishLocked();
  return {};
}

Expected<void> FakeSession::Resume() {
  std::lock_guard lock(mutex_);
  calls_.push_back("resume");
  if (!paused_) return MakeError(ErrorCode::kUnsupported, "nothing to resume: not paused");
  paused_ = false;
  snapshot_.mode = snapshot_.goal ? "goto" : "idle";
  PublishLocked();
  return {};
}

Expected<void> FakeSession::ReturnHome() {
  Point2 home;
  {
    std::lock_guard lock(mutex_);
    calls_.push_back("home");
    home = home_.translation();
  }
  auto answer = SetGoal(home);
  if (!answer) return tl::unexpected(answer.error());
  return {};
}

Expected<void> FakeSession::Relocalize() {
  std::lock_guard lock(mutex_);
  calls_.push_back("relocalize");
  snapshot_.status_text = "relocalized";
  PublishLocked();
  return {};
}

Expected<void> FakeSession::SetPose(Pose2 T_map_base) {
  std::lock_guard lock(mutex_);
  calls_.push_back("pose");
  snapshot_.T_map_base = T_map_base;
  PublishLocked();
  return {};
}

Expected<void> FakeSession::SaveMap(const std::string& yaml_path) {
  std::lock_guard lock(mutex_);
  calls_.push_back("save");
  return mapping::SaveRosMap(map_, yaml_path);
}

}  // namespace floornav::app::web
