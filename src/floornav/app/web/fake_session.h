// FakeSession: a scripted stand-in Session for the server's API tests (and for trying the page
// without a navigator). A walled 10 m x 8 m room with one inner wall; the robot drives straight
// at the goal at a fixed speed whenever Tick() advances time, or at real time once
// StartRealTime() runs it in its own thread. Explore() publishes a scripted picture of two
// frontiers and a view. No algorithm of floornav runs here.
#pragma once

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "floornav/app/web/session.h"

namespace floornav::app::web {

class FakeSession final : public Session {
 public:
  FakeSession();
  ~FakeSession() override;

  // Advances the scripted robot by dt_s and publishes a new snapshot.
  void Tick(double dt_s);
  // Ticks at `rate_hz` in a background thread until destruction.
  void StartRealTime(double rate_hz = 20.0);

  // The calls the server made, for tests: "goal", "stop", "resume", ...
  std::vector<std::string> Calls() const;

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
  void PublishLocked();

  mutable std::mutex mutex_;
  mutable std::condition_variable updated_;
  mapping::OccupancyGrid map_;
  mapping::OccupancyGrid grown_;
  SessionSnapshot snapshot_;
  Pose2 home_;
  bool paused_ = false;
  std::vector<std::string> calls_;
  cv::Mat camera_;
  cv::Mat mask_;
  std::atomic<bool> stop_thread_{false};
  std::thread thread_;
};

}  // namespace floornav::app::web
