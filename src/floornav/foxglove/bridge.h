// The Foxglove outputs of a run: the channels floornav publishes (docs/foxglove.md), encoded
// from one RobotFrame per control cycle, sent live (FoxgloveBridge) and/or recorded
// (McapRecorder).
//
// Live, from a control loop (serve, mission):
//   auto bridge = FoxgloveBridge::Start(options, camera, sonar_layout, on_goal);
//   every cycle: bridge->Submit(FrameFromNavigator(navigator, cycle));  // copies, never blocks
//   bridge->Stop();
// Recording (record, mission --mcap):
//   auto recorder = McapRecorder::Open("run.mcap", options, camera, sonar_layout);
//   every cycle: recorder->Record(FrameFromNavigator(navigator, cycle));  // encodes and writes
//   recorder->Finish();   // on a clean stop (Ctrl-C included); the destructor does it too
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/foxglove/encoders.h"
#include "floornav/foxglove/mcap_writer.h"
#include "floornav/foxglove/ws_server.h"
#include "floornav/robot/recording.h"

namespace floornav::nav {
class Navigator;
struct ExplorePicture;
}  // namespace floornav::nav

namespace floornav::foxglove {

// What one control cycle hands to Foxglove. Optional parts are only set when they changed.
struct RobotFrame {
  double time_s = 0.0;
  Pose2 T_map_odom;
  Pose2 T_map_base;
  std::optional<Pose2> true_pose;  // simulator only: map -> base_link_truth
  cv::Mat camera;                  // a new frame (BGR), or empty
  cv::Mat floor_mask;              // its floor mask (non-zero = floor), or empty
  std::optional<mapping::OccupancyGrid> map;
  std::optional<robot::SonarScan> sonar;
  std::vector<Point2> path;
  std::vector<Point2> trajectory;
  std::optional<planning::CSpaceGrid> grown;
  std::optional<std::vector<std::pair<Point2, Point2>>> graph;
  // The navigator's exploration picture (shared, null when not exploring frontiers): sent on
  // /explore when it changes, and a picture repeated at map_rate_hz for late subscribers.
  std::shared_ptr<const nav::ExplorePicture> exploration;
  std::string mode;
  std::string status_text;
};

// The camera as Foxglove needs it: its intrinsics and where it sits on the robot.
struct CameraInfo {
  int width_px = 0;
  int height_px = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  std::vector<double> distortion;  // plumb_bob, may be empty
  Transform3 T_base_camera;        // the optical frame in base_link
};
// From the navigator's floor camera and K (the lens model's K when it has one).
Expected<CameraInfo> MakeCameraInfo(const camera::FloorCamera& camera, const Eigen::Matrix3d& K);

struct BridgeOptions {
  int jpeg_quality = 80;
  int sonar_bins = 360;
  double map_rate_hz = 2.0;          // the map, grown obstacles and graph at most this often
  double calibration_rate_hz = 1.0;  // /camera/calibration is repeated for late subscribers
  double status_rate_hz = 1.0;       // /status repeats even when the text does not change
  double trajectory_rate_hz = 2.0;
};
Expected<void> Validate(const BridgeOptions& o);

template <class V>
void VisitFields(BridgeOptions& o, V& v) {
  v("jpeg_quality", o.jpeg_quality);
  v("sonar_bins", o.sonar_bins);
  v("map_rate_hz", o.map_rate_hz);
  v("calibration_rate_hz", o.calibration_rate_hz);
  v("status_rate_hz", o.status_rate_hz);
  v("trajectory_rate_hz", o.trajectory_rate_hz);
}

// The channels, in id order (ids start at 1).
struct Topic {
  std::uint32_t id = 0;
  std::string topic;
  std::string_view schema_name;
};
const std::vector<Topic>& Topics();

// A RobotFrame from the navigator after a cycle, under the caller's lock on it. `new_frame`:
// the cycle took a camera frame (it is copied). The map, grown obstacles and graph are copied
// when `with_map` (the caller throttles them: building the map costs milliseconds).
RobotFrame FrameFromNavigator(const nav::Navigator& navigator, double time_s, bool new_frame,
                              bool with_map, const std::optional<robot::SonarScan>& sonar);

struct EncodedMessage {
  std::uint32_t channel = 0;
  std::uint64_t time_ns = 0;
  std::string payload;
};

// Turns RobotFrames into messages, rate-limiting what BridgeOptions says.
class FrameEncoder {
 public:
  FrameEncoder(BridgeOptions options, CameraInfo camera,
               std::vector<robot::SonarTransducer> sonar_layout);
  // `wanted(channel)` says which channels to encode at all (live: those with subscribers).
  std::vector<EncodedMessage> Encode(const RobotFrame& frame,
                                     const std::function<bool(std::uint32_t)>& wanted);

 private:
  bool Due(std::uint32_t channel, double time_s, double rate_hz);
  BridgeOptions options_;
  CameraInfo camera_;
  std::vector<robot::SonarTransducer> sonar_layout_;
  std::map<std::uint32_t, double> last_sent_s_;
  std::string last_status_;
  std::shared_ptr<const nav::ExplorePicture> last_exploration_;  // the last sent
};

struct BridgeStats {
  std::uint64_t frames = 0;           // frames encoded
  std::uint64_t frames_replaced = 0;  // submitted while the previous one waited (latest wins)
  WsStats server;
};

class FoxgloveBridge {
 public:
  using GoalHandler = std::function<void(const Pose2& goal_map)>;
  // Starts the WebSocket server and the encoding thread. Errors: kInvalidArgument (options),
  // kIo (cannot bind).
  static Expected<std::unique_ptr<FoxgloveBridge>> Start(
      BridgeOptions options, WsServerOptions server, CameraInfo camera,
      std::vector<robot::SonarTransducer> sonar_layout, GoalHandler on_goal);
  ~FoxgloveBridge();  // Stop()

  // Hands a frame to the encoding thread and returns at once. A frame not yet encoded when
  // the next arrives is merged into it (the newer values win; a camera frame or map it carried
  // is kept unless the newer one has its own).
  void Submit(RobotFrame frame);
  int port() const;
  std::string Url() const;
  BridgeStats Stats() const;
  void Stop();  // idempotent

  struct Impl;

 private:
  explicit FoxgloveBridge(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

class McapRecorder {
 public:
  // Creates the file (PATH.part until Finish) with every channel of Topics(), and with
  // `with_inputs` the raw-input channels of recording_channels.h after them (a replay reads
  // those).
  static Expected<std::unique_ptr<McapRecorder>> Open(
      const std::string& path, McapWriterOptions mcap, BridgeOptions options, CameraInfo camera,
      std::vector<robot::SonarTransducer> sonar_layout, bool with_inputs = false);
  ~McapRecorder();  // Finish()

  // Encodes and writes one frame on the calling thread (thread-safe).
  Expected<void> Record(const RobotFrame& frame);
  // The raw inputs (opened `with_inputs`): the recording's header, once, before any frame; then
  // per camera frame its line with its image (PNG, lossless) and, when not empty, its labels
  // (the label image as a recording folder stores it). The line's `image` and `labels` are set
  // to the topics that hold them. kInvalidArgument out of that order or without the channels.
  Expected<void> RecordHeader(const robot::RecordingHeader& header);
  Expected<void> RecordInputs(robot::RecordedFrame frame, const cv::Mat& image,
                              const cv::Mat& labels);
  Expected<void> Finish();
  std::uint64_t bytes_written() const;
  std::uint64_t message_count() const;

 private:
  McapRecorder(std::unique_ptr<McapWriter> writer, FrameEncoder encoder);
  Expected<void> WriteInput(std::string_view topic, double time_s, std::string_view payload);
  mutable std::mutex mutex_;
  std::unique_ptr<McapWriter> writer_;
  FrameEncoder encoder_;
  std::map<std::string_view, std::uint16_t> input_channels_;  // topic -> id (with_inputs)
  bool header_written_ = false;
};

}  // namespace floornav::foxglove
