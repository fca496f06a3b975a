// LiveSession: the real thing behind the web page. A background thread runs the simulator and
// the Navigator at real time (one Navigator::Update() per control cycle, a camera frame every
// camera period) and publishes a SessionSnapshot after every cycle; the operator's commands are
// forwarded to the Navigator under the same lock as Update() (the Navigator is not
// thread-safe). Request threads read snapshots under a separate, short lock, so a slow cycle
// never makes the page wait for state.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "floornav/app/web/session.h"
#include "floornav/nav/navigator.h"
#include "floornav/sim/simulator.h"

namespace floornav::app::web {

struct LiveSessionOptions {
  double control_rate_hz = 10.0;  // Navigator::Update() cycles per simulated second
  double camera_rate_hz = 5.0;    // frames rendered and given to the navigator per second
  double time_scale = 1.0;        // simulated seconds per wall-clock second
  std::size_t max_trajectory_points = 20000;
};
Expected<void> Validate(const LiveSessionOptions& o);

class LiveSession final : public Session {
 public:
  // The simulator in `world` with the navigator on its true floor camera. `reference` (a map
  // of the world, optional) lets the navigator relocalize. Errors: kInvalidArgument/kConfig
  // for bad options.
  static Expected<std::unique_ptr<LiveSession>> CreateSimulated(
      sim::World world, sim::SimulatorOptions sim_options, nav::NavigatorOptions nav_options,
      LiveSessionOptions options, std::optional<mapping::OccupancyGrid> reference = {});
  ~LiveSession() override;

  // What a cycle observer sees: the robot and the navigator right after a control cycle.
  struct CycleView {
    const nav::Navigator& navigator;
    const sim::Simulator& sim;
    const std::optional<robot::SonarScan>& sonar;  // the latest reading
    bool new_frame;                                // the cycle took a camera frame
  };
  // Called after every control cycle on the session's thread, under the navigator's lock:
  // copy what is needed and return (the Foxglove publisher hands it to its own thread). Set
  // before Start().
  void SetCycleObserver(std::function<void(const CycleView&)> observer);

  // Starts the background thread (idempotent).
  void Start();
  // Runs `cycles` control cycles on the calling thread, as fast as possible (tests; not while
  // the thread runs).
  void RunCycles(int cycles);

  SessionSnapshot Snapshot() const override;
  bool WaitForUpdate(std::uint64_t after_sequence, Duration timeout) const override;
  Expected<MapLayer> Map(Layer layer) const override;
  cv::Mat CameraImage() const override;
  cv::Mat FloorMask() const override;
  Expected<GoalAnswer> SetGoal(Point2 goal_map) override;
  Expected<void> Explore() override;
  Expected<void> Stop() override;
  Expected<void> Resume() override;
  Expected<void> ReturnHome() override;
  Expected<void> Relocalize() override;
  Expected<void> SetPose(Pose2 T_map_base) override;
  Expected<void> SaveMap(const std::string& yaml_path) override;

 private:
  LiveSession(std::unique_ptr<sim::Simulator> sim, std::unique_ptr<nav::Navigator> navigator,
              LiveSessionOptions options, mapping::GridGeometry view);
  void CycleLocked();                              // under nav_mutex_
  void PublishLocked(bool new_frame);              // under nav_mutex_; takes snapshot_mutex_
  mapping::OccupancyGrid MapOnViewLocked() const;  // under nav_mutex_

  LiveSessionOptions options_;
  mapping::GridGeometry view_;  // the fixed frame the map is served in (world bounds)

  // The robot and the navigator: every access under nav_mutex_.
  mutable std::mutex nav_mutex_;
  std::unique_ptr<sim::Simulator> sim_;
  std::unique_ptr<nav::Navigator> navigator_;
  double next_frame_s_ = 0.0;
  std::optional<robot::SonarScan> last_sonar_;
  std::function<void(const CycleView&)> observer_;

  // What request threads read: under snapshot_mutex_.
  mutable std::mutex snapshot_mutex_;
  mutable std::condition_variable updated_;
  SessionSnapshot snapshot_;
  cv::Mat camera_;
  cv::Mat mask_;
  mutable std::optional<MapLayer> map_cache_;
  mutable std::optional<MapLayer> grown_cache_;
  std::vector<Point2> trajectory_;
  // Rates measured over the last second of wall-clock time.
  std::chrono::steady_clock::time_point rate_window_start_;
  int rate_cycles_ = 0;
  int rate_frames_ = 0;

  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace floornav::app::web
