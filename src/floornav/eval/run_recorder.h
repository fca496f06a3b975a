// Records a run, simulated or on a real robot, in the recording format of `floornav record`
// (docs/recording-format.md): one line per camera frame with the odometry, the sonar ranges and
// the velocity command of that control cycle (and, in the simulator, the true pose and the
// collision count). `floornav map --recording` and `floornav replay` re-run the pipeline on it.
#pragma once

#include <optional>
#include <string>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/nav/types.h"
#include "floornav/robot/robot_base.h"
#include "floornav/sim/recording.h"

namespace floornav::eval {

// What the simulator alone knows about a cycle.
struct SimTruth {
  Pose2 pose;
  int collisions = 0;
};

class RunRecorder {
 public:
  // Creates DIR (and DIR/frames) with the header; kIo when DIR cannot be written.
  static Expected<RunRecorder> Create(const std::string& dir, const sim::RecordingHeader& header);

  // Appends one frame: writes its image (PNG, atomically), then its line. `time_s` is seconds
  // since the run started.
  Expected<void> Add(double time_s, const robot::Frame& frame, const robot::Odometry& odometry,
                     const std::optional<robot::SonarScan>& sonar, nav::VelocityCommand command,
                     const std::optional<SimTruth>& truth);

  // Flushes and closes frames.jsonl; idempotent.
  Expected<void> Close() { return writer_.Close(); }

  int frames() const { return frames_; }
  const std::string& dir() const { return writer_.dir(); }

 private:
  explicit RunRecorder(sim::RecordingWriter writer) : writer_(std::move(writer)) {}
  sim::RecordingWriter writer_;
  int frames_ = 0;
};

}  // namespace floornav::eval
