// The Foxglove outputs of a control loop (`floornav mission --mcap / --foxglove-port`): an MCAP
// recording with the raw inputs, the live server, or both, fed once per control cycle on the
// loop's thread; and the goals Foxglove clients publish, queued for that loop.
//
//   auto streams = RunStreams::Open(options, camera, sonar_layout);
//   every cycle:  if (auto goal = streams->TakeGoal()) navigator.SetGoal(*goal);
//                 ... navigator.Update(inputs) ...
//                 streams->OnCycle({navigator, inputs, command, truth});
//   at the end:   streams->Finish();
//
// A goal never touches the navigator from the network thread: the server's callback only
// stores it in the GoalQueue, and the loop applies it between two cycles.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/foxglove/bridge.h"
#include "floornav/nav/navigator.h"
#include "floornav/robot/recording.h"

namespace floornav::foxglove {

// Goals handed from a network thread to a control loop: the newest wins (a goal not yet taken
// is replaced and counted). Thread-safe.
class GoalQueue {
 public:
  void Push(const Pose2& goal_map);
  std::optional<Pose2> Take();
  std::uint64_t received() const;
  std::uint64_t replaced() const;  // pushed over a goal the loop had not taken yet

 private:
  mutable std::mutex mutex_;
  std::optional<Pose2> pending_;
  std::uint64_t received_ = 0, replaced_ = 0;
};

struct RunStreamsOptions {
  std::string mcap_path;   // "": no recording
  int foxglove_port = -1;  // -1: no live server; 0: any free port
  WsServerOptions server;  // bind address and token (the port is foxglove_port)
  BridgeOptions bridge;
  McapWriterOptions mcap;
  // Live: the loop is held to at most this many simulated seconds per real second, so a viewer
  // sees the run at a watchable pace (0: as fast as it runs).
  double time_scale = 0.0;
};
Expected<void> Validate(const RunStreamsOptions& o);

// One control cycle as the streams take it (references valid during OnCycle only).
struct CycleView {
  const nav::Navigator& navigator;
  const nav::SensorInputs& inputs;
  nav::VelocityCommand command;
  std::optional<Pose2> true_pose;  // simulator: at the sensing instant
  int collisions = 0;              // simulator: so far
  // The robot base's transducers, in the order of the sonar ranges: the recording's header
  // takes them from the first cycle (a driver may place them otherwise than the configuration).
  const std::vector<robot::SonarTransducer>* sonar_layout = nullptr;
};

struct RunStreamsStats {
  std::uint64_t cycles = 0;
  std::uint64_t frames_recorded = 0;  // camera frames in the MCAP file
  std::uint64_t mcap_bytes = 0;
  std::uint64_t goals_received = 0, goals_applied = 0;
  BridgeStats live;
  std::string record_error;  // why the recording stopped early ("" if it did not)
};

class RunStreams {
 public:
  // Opens the MCAP file (PATH.part until Finish) and/or starts the server. `header` is the
  // recording's header (its inputs: camera, sonar layout), recorded with the first cycle.
  // Errors: kInvalidArgument (options), kIo (cannot create the file, cannot bind).
  static Expected<std::unique_ptr<RunStreams>> Open(RunStreamsOptions options, CameraInfo camera,
                                                    robot::RecordingHeader header);
  ~RunStreams();  // Finish()

  // Records and publishes one cycle. Never fails: a recording that cannot be written stops (the
  // robot goes on) and Finish() reports why. Holds the loop to time_scale when live.
  void OnCycle(const CycleView& cycle);
  // The newest goal a client published since the last call (map frame). Counts it as applied.
  std::optional<Pose2> TakeGoal();

  // Finishes the recording (renames PATH.part to PATH) and stops the server. Idempotent;
  // returns the recording's first error.
  Expected<void> Finish();

  std::string LiveUrl() const;  // "" without a server
  int LivePort() const;         // -1 without a server
  RunStreamsStats Stats() const;

 private:
  RunStreams() = default;
  void Record(const CycleView& cycle, const RobotFrame& view);
  void Pace(double time_s);

  RunStreamsOptions options_;
  robot::RecordingHeader header_;
  std::unique_ptr<McapRecorder> recorder_;
  std::unique_ptr<FoxgloveBridge> bridge_;
  std::shared_ptr<GoalQueue> goals_;
  double next_map_s_ = 0.0;
  std::optional<double> start_time_s_;
  std::chrono::steady_clock::time_point start_wall_;
  int frame_index_ = 0;
  bool header_recorded_ = false;
  std::uint64_t cycles_ = 0, goals_applied_ = 0;
  std::optional<Expected<void>> finished_;
  Expected<void> record_status_;
};

}  // namespace floornav::foxglove
