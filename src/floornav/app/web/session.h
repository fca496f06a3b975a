// The seam between the web server and whatever drives the robot: the server only reads
// snapshots and forwards the operator's commands through this interface.
//
// Implementations: LiveSession (live_session.h: the simulator or a real base run by the
// Navigator in a background thread at real time) and FakeSession (fake_session.h: a scripted
// stand-in for the API tests). Every method is thread-safe; the server calls them from its
// request threads.
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "floornav/core/clock.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/robot/robot_model.h"

namespace floornav::nav {
struct ExplorePicture;  // floornav/nav/explorer.h (kept out: the server's headers stay light)
}  // namespace floornav::nav

namespace floornav::app::web {

struct SonarReading {
  Pose2 T_base_sonar;  // mount pose on the robot
  double range_m = 0.0;
};

// One consistent view of the session, taken under the session's lock.
struct SessionSnapshot {
  std::uint64_t sequence = 0;      // grows with every control cycle
  double time_s = 0.0;             // session time
  std::string mode;                // "idle", "goto", "explore", "paused", "home", "relocalize", ...
  std::string status_text;         // one readable line for the operator
  Pose2 T_map_base;                // the navigator's estimate of the robot
  std::optional<Pose2> true_pose;  // ground truth, when simulated
  std::optional<Point2> goal;
  std::vector<Point2> path;        // planned path, robot first
  std::vector<Point2> trajectory;  // driven path (estimated poses), oldest first
  double linear_mps = 0.0;
  double angular_radps = 0.0;
  double localization_confidence = 0.0;  // 0..1, of the last accepted map match
  bool localized = true;                 // false while the pose is being searched for
  bool has_reference_map = false;        // false: the pose is odometry only
  double cycle_hz = 0.0;                 // measured control-loop rate
  double camera_hz = 0.0;                // measured camera-frame rate
  std::vector<SonarReading> sonar;
  double sonar_beam_width_rad = robot::SonarRing{}.beam_width_rad;
  double sonar_max_range_m = robot::SonarRing{}.max_range_m;
  // The disc the page draws the robot as: robot::BoundingRadiusM of the robot model's footprint.
  double robot_radius_m = robot::BoundingRadiusM(robot::Footprint{});
  // The exploration's frontiers and chosen view (nav::NavigatorState::exploration), shared with
  // the navigator; null when the robot is not exploring frontiers.
  std::shared_ptr<const nav::ExplorePicture> exploration;
  std::uint64_t map_version = 0;    // changes whenever the map (or its C-space) changes
  std::uint64_t image_version = 0;  // changes with every new camera frame and mask
};

// A map layer with the version it was taken at.
struct MapLayer {
  std::uint64_t version = 0;
  mapping::OccupancyGrid grid;
};

enum class Layer { kMap, kGrown };

// The planner's answer to a goal.
struct GoalAnswer {
  std::vector<Point2> path;
  double length_m = 0.0;
};

class Session {
 public:
  virtual ~Session() = default;

  virtual SessionSnapshot Snapshot() const = 0;
  // Waits until a snapshot newer than `after_sequence` exists or `timeout` passes; returns
  // whether one does. Used by the live event stream.
  virtual bool WaitForUpdate(std::uint64_t after_sequence, Duration timeout) const = 0;
  // kMap: the map as built; kGrown: obstacles grown by the planner's C-space (kUnsupported
  // when the session has no planner map yet).
  virtual Expected<MapLayer> Map(Layer layer) const = 0;
  // The latest camera frame (CV_8UC3) and binary floor mask (CV_8UC1, 255 = floor); empty
  // Mats before the first frame.
  virtual cv::Mat CameraImage() const = 0;
  virtual cv::Mat FloorMask() const = 0;

  // The planner's answer: kGoalBlocked, kNoPath, kOutOfMap, ... are returned as they are.
  virtual Expected<GoalAnswer> SetGoal(Point2 goal_map) = 0;
  virtual Expected<void> Explore() = 0;
  virtual Expected<void> Stop() = 0;  // pauses the mission; the robot halts
  virtual Expected<void> Resume() = 0;
  virtual Expected<void> ReturnHome() = 0;
  virtual Expected<void> Relocalize() = 0;
  virtual Expected<void> SetPose(Pose2 T_map_base) = 0;
  // Writes the current map as a ROS map (yaml_path and the PGM beside it).
  virtual Expected<void> SaveMap(const std::string& yaml_path) = 0;
};

}  // namespace floornav::app::web
