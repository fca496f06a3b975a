#include "floornav/eval/run_recorder.h"

#include <utility>

#include "floornav/core/image_io.h"

namespace floornav::eval {

Expected<RunRecorder> RunRecorder::Create(const std::string& dir,
                                          const sim::RecordingHeader& header) {
  auto writer = sim::RecordingWriter::Create(dir, header);
  if (!writer) return tl::unexpected(writer.error());
  return RunRecorder(std::move(*writer));
}

Expected<void> RunRecorder::Add(double time_s, const robot::Frame& frame,
                                const robot::Odometry& odometry,
                                const std::optional<robot::SonarScan>& sonar,
                                nav::VelocityCommand command,
                                const std::optional<SimTruth>& truth) {
  if (frame.bgr.empty())
    return MakeError(ErrorCode::kInvalidArgument, "recording: frame {} has no image", frames_);
  sim::RecordedFrame rec;
  rec.index = frames_;
  rec.time_s = time_s;
  rec.odom_pose = odometry.T_odom_base;
  if (sonar) rec.sonar_ranges_m = sonar->ranges_m;
  rec.image = sim::RecordingWriter::FramePath(frames_);
  rec.command = std::make_pair(command.linear_mps, command.angular_radps);
  if (truth) {
    rec.true_pose = truth->pose;
    rec.collisions = truth->collisions;
  }
  if (auto ok = WriteImageAtomic(writer_.dir() + "/" + rec.image, frame.bgr); !ok) return ok;
  if (auto ok = writer_.Append(rec); !ok) return ok;
  ++frames_;
  return {};
}

}  // namespace floornav::eval
