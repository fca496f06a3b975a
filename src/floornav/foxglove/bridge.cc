#include "floornav/foxglove/bridge.h"

#include <fmt/format.h>

#include <condition_variable>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "floornav/foxglove/recording_channels.h"
#include "floornav/foxglove/schemas.h"
#include "floornav/nav/navigator.h"

namespace floornav::foxglove {
namespace {

enum Channel : std::uint32_t {
  kMapChannel = 1,
  kTfChannel,
  kImageChannel,
  kMaskChannel,
  kCalibrationChannel,
  kSonarChannel,
  kPlanChannel,
  kTrajectoryChannel,
  kGrownChannel,
  kGraphChannel,
  kStatusChannel,
  kExploreChannel,
};

// A new part replaces the old one; an absent new part keeps the old (not yet sent) one.
void MergeInto(RobotFrame& older, RobotFrame newer) {
  if (newer.camera.empty()) newer.camera = std::move(older.camera);
  if (newer.floor_mask.empty()) newer.floor_mask = std::move(older.floor_mask);
  if (!newer.map) newer.map = std::move(older.map);
  if (!newer.sonar) newer.sonar = std::move(older.sonar);
  if (!newer.grown) newer.grown = std::move(older.grown);
  if (!newer.graph) newer.graph = std::move(older.graph);
  older = std::move(newer);
}

}  // namespace

const std::vector<Topic>& Topics() {
  static const std::vector<Topic> topics = {
      {kMapChannel, "/map", kGrid},
      {kTfChannel, "/tf", kFrameTransform},
      {kImageChannel, std::string(kCameraImageTopic), kCompressedImage},
      {kMaskChannel, "/camera/floor_mask", kCompressedImage},
      {kCalibrationChannel, "/camera/calibration", kCameraCalibration},
      {kSonarChannel, "/sonar", kLaserScan},
      {kPlanChannel, "/plan", kSceneUpdate},
      {kTrajectoryChannel, "/trajectory", kSceneUpdate},
      {kGrownChannel, "/planner/grown", kSceneUpdate},
      {kGraphChannel, "/planner/graph", kSceneUpdate},
      {kStatusChannel, "/status", kLog},
      {kExploreChannel, "/explore", kSceneUpdate},
  };
  return topics;
}

Expected<void> Validate(const BridgeOptions& o) {
  if (o.jpeg_quality < 1 || o.jpeg_quality > 100) {
    return MakeError(ErrorCode::kInvalidArgument, "jpeg_quality must be in [1, 100]");
  }
  if (o.sonar_bins < 8 || o.sonar_bins > 3600) {
    return MakeError(ErrorCode::kInvalidArgument, "sonar_bins must be in [8, 3600]");
  }
  for (double rate :
       {o.map_rate_hz, o.calibration_rate_hz, o.status_rate_hz, o.trajectory_rate_hz}) {
    if (!(rate > 0 && rate <= 100)) {
      return MakeError(ErrorCode::kInvalidArgument, "rates must be in (0, 100] Hz");
    }
  }
  return {};
}

Expected<CameraInfo> MakeCameraInfo(const camera::FloorCamera& camera, const Eigen::Matrix3d& K) {
  auto pose = CameraInBase(camera, K);
  if (!pose) return tl::unexpected(pose.error());
  CameraInfo info;
  info.width_px = camera.width_px;
  info.height_px = camera.height_px;
  info.K = K;
  if (camera.lens) info.distortion = camera.lens->distortion;
  info.T_base_camera = *pose;
  return info;
}

RobotFrame FrameFromNavigator(const nav::Navigator& navigator, double time_s, bool new_frame,
                              bool with_map, const std::optional<robot::SonarScan>& sonar) {
  const nav::NavigatorState state = navigator.State();
  RobotFrame f;
  f.time_s = time_s;
  f.T_map_odom = state.T_map_odom;
  f.T_map_base = state.T_map_base;
  if (new_frame) {
    f.camera = navigator.LastFrame().clone();
    f.floor_mask = navigator.LastMask().clone();
  }
  if (with_map) {
    f.map = navigator.MapSnapshot();
    const auto& planner = navigator.Planner();
    if (planner.HasMap()) {
      f.grown = planner.CSpace();
      f.grown->blocked = f.grown->blocked.clone();
      f.graph = planner.GraphLinks();
    }
  }
  f.sonar = sonar;
  f.path = state.path.waypoints;
  if (!f.path.empty()) f.path.front() = state.T_map_base.translation();
  f.trajectory.reserve(state.trajectory.size() + 1);
  for (const Pose2& p : state.trajectory) f.trajectory.push_back(p.translation());
  f.trajectory.push_back(state.T_map_base.translation());
  f.exploration = state.exploration;
  f.mode = std::string(nav::ToString(state.mode));
  f.status_text = state.status_text;
  return f;
}

FrameEncoder::FrameEncoder(BridgeOptions options, CameraInfo camera,
                           std::vector<robot::SonarTransducer> sonar_layout)
    : options_(options), camera_(std::move(camera)), sonar_layout_(std::move(sonar_layout)) {}

bool FrameEncoder::Due(std::uint32_t channel, double time_s, double rate_hz) {
  const auto it = last_sent_s_.find(channel);
  if (it != last_sent_s_.end() && time_s >= it->second && time_s - it->second < 1.0 / rate_hz) {
    return false;
  }
  last_sent_s_[channel] = time_s;
  return true;
}

std::vector<EncodedMessage> FrameEncoder::Encode(const RobotFrame& f,
                                                 const std::function<bool(std::uint32_t)>& wanted) {
  std::vector<EncodedMessage> out;
  const std::uint64_t t = ToNanoseconds(f.time_s);
  auto add = [&](std::uint32_t channel, std::string payload) {
    out.push_back({channel, t, std::move(payload)});
  };
  if (wanted(kTfChannel)) {
    const Pose2 T_odom_base = Inverse(f.T_map_odom) * f.T_map_base;
    add(kTfChannel, EncodeFrameTransform("map", "odom", ToTransform3(f.T_map_odom), f.time_s));
    add(kTfChannel, EncodeFrameTransform("odom", "base_link", ToTransform3(T_odom_base), f.time_s));
    add(kTfChannel, EncodeFrameTransform("base_link", "camera", camera_.T_base_camera, f.time_s));
    if (f.true_pose) {
      add(kTfChannel,
          EncodeFrameTransform("map", "base_link_truth", ToTransform3(*f.true_pose), f.time_s));
    }
  }
  if (!f.camera.empty() && wanted(kImageChannel)) {
    if (auto jpeg = EncodeJpeg(f.camera, options_.jpeg_quality)) {
      add(kImageChannel, EncodeCompressedImage(*jpeg, "camera", f.time_s));
    }
  }
  if (!f.floor_mask.empty() && wanted(kMaskChannel)) {
    cv::Mat gray = f.floor_mask;
    if (gray.channels() != 1) cv::cvtColor(f.floor_mask, gray, cv::COLOR_BGR2GRAY);
    if (auto png = EncodeMaskPng(gray)) {
      add(kMaskChannel, EncodeCompressedImage(*png, "camera", f.time_s, "png"));
    }
  }
  if (wanted(kCalibrationChannel) &&
      Due(kCalibrationChannel, f.time_s, options_.calibration_rate_hz)) {
    add(kCalibrationChannel, EncodeCameraCalibration(camera_.width_px, camera_.height_px, camera_.K,
                                                     camera_.distortion, "camera", f.time_s));
  }
  if (f.map && wanted(kMapChannel)) add(kMapChannel, EncodeGrid(*f.map, f.time_s));
  if (f.grown && wanted(kGrownChannel))
    add(kGrownChannel, EncodeGrownObstacles(*f.grown, f.time_s));
  if (f.graph && wanted(kGraphChannel))
    add(kGraphChannel, EncodeVisibilityGraph(*f.graph, f.time_s));
  if (f.sonar && wanted(kSonarChannel)) {
    add(kSonarChannel, EncodeSonar(*f.sonar, sonar_layout_, f.time_s, options_.sonar_bins));
  }
  if (wanted(kPlanChannel)) {
    add(kPlanChannel, EncodePolyline("plan", f.path, {0.1, 0.8, 0.2, 1.0}, 0.05, f.time_s));
  }
  if (wanted(kTrajectoryChannel) &&
      Due(kTrajectoryChannel, f.time_s, options_.trajectory_rate_hz)) {
    add(kTrajectoryChannel,
        EncodePolyline("trajectory", f.trajectory, {0.2, 0.4, 1.0, 1.0}, 0.03, f.time_s));
  }
  // A picture repeats for late subscribers; no picture is sent once (it clears the drawing).
  if (wanted(kExploreChannel) &&
      (f.exploration != last_exploration_ ||
       (f.exploration && Due(kExploreChannel, f.time_s, options_.map_rate_hz)))) {
    last_exploration_ = f.exploration;
    add(kExploreChannel, EncodeExploration(f.exploration.get(), f.time_s));
  }
  const std::string status = f.mode + ": " + f.status_text;
  if (wanted(kStatusChannel) &&
      (status != last_status_ || Due(kStatusChannel, f.time_s, options_.status_rate_hz))) {
    last_status_ = status;
    const LogLevel level = f.mode == "failed" ? LogLevel::kError : LogLevel::kInfo;
    add(kStatusChannel, EncodeLog(level, status, "navigator", f.time_s));
  }
  return out;
}

// ---- FoxgloveBridge --------------------------------------------------------------------------

struct FoxgloveBridge::Impl {
  explicit Impl(FrameEncoder e) : encoder(std::move(e)) {}
  FrameEncoder encoder;  // the encoding thread's only
  std::unique_ptr<WsServer> server;
  std::thread thread;
  mutable std::mutex mutex;
  std::condition_variable wake;
  std::optional<RobotFrame> pending;
  bool stop = false;
  std::uint64_t frames = 0, replaced = 0;

  void Run() {
    for (;;) {
      RobotFrame frame;
      {
        std::unique_lock lock(mutex);
        wake.wait(lock, [&] { return stop || pending; });
        if (stop) return;
        frame = std::move(*pending);
        pending.reset();
      }
      const auto messages =
          encoder.Encode(frame, [&](std::uint32_t c) { return server->HasSubscribers(c); });
      for (const auto& m : messages) server->Publish(m.channel, m.time_ns, m.payload);
      std::lock_guard lock(mutex);
      ++frames;
    }
  }
};

FoxgloveBridge::FoxgloveBridge(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FoxgloveBridge::~FoxgloveBridge() { Stop(); }

Expected<std::unique_ptr<FoxgloveBridge>> FoxgloveBridge::Start(
    BridgeOptions options, WsServerOptions server, CameraInfo camera,
    std::vector<robot::SonarTransducer> sonar_layout, GoalHandler on_goal) {
  if (auto ok = Validate(options); !ok) return tl::unexpected(ok.error());
  std::vector<WsChannel> channels;
  for (const Topic& t : Topics()) {
    WsChannel c;
    c.id = t.id;
    c.topic = t.topic;
    c.schema_name = std::string(t.schema_name);
    c.schema = JsonSchema(t.schema_name);
    channels.push_back(std::move(c));
  }
  auto impl =
      std::make_unique<Impl>(FrameEncoder(options, std::move(camera), std::move(sonar_layout)));
  auto on_message = [on_goal = std::move(on_goal)](const WsClientMessage& m) {
    if (m.topic != "/goal" || !on_goal) return;
    if (auto goal = DecodeGoal(m.payload)) on_goal(*goal);
  };
  std::string error;
  impl->server = WsServer::Start(std::move(server), std::move(channels), on_message, &error);
  if (!impl->server) {
    return MakeError(
        error.find("cannot") != std::string::npos ? ErrorCode::kIo : ErrorCode::kInvalidArgument,
        "Foxglove server: {}", error);
  }
  Impl* m = impl.get();
  impl->thread = std::thread([m] { m->Run(); });
  return std::unique_ptr<FoxgloveBridge>(new FoxgloveBridge(std::move(impl)));
}

void FoxgloveBridge::Submit(RobotFrame frame) {
  {
    std::lock_guard lock(impl_->mutex);
    if (impl_->stop) return;
    if (impl_->pending) {
      ++impl_->replaced;
      MergeInto(*impl_->pending, std::move(frame));
    } else {
      impl_->pending = std::move(frame);
    }
  }
  impl_->wake.notify_one();
}

int FoxgloveBridge::port() const { return impl_->server->port(); }
std::string FoxgloveBridge::Url() const { return impl_->server->Url(); }

BridgeStats FoxgloveBridge::Stats() const {
  BridgeStats s;
  {
    std::lock_guard lock(impl_->mutex);
    s.frames = impl_->frames;
    s.frames_replaced = impl_->replaced;
  }
  s.server = impl_->server->Stats();
  return s;
}

void FoxgloveBridge::Stop() {
  {
    std::lock_guard lock(impl_->mutex);
    if (impl_->stop) return;
    impl_->stop = true;
  }
  impl_->wake.notify_one();
  if (impl_->thread.joinable()) impl_->thread.join();
  impl_->server->Stop();
}

// ---- McapRecorder ----------------------------------------------------------------------------

McapRecorder::McapRecorder(std::unique_ptr<McapWriter> writer, FrameEncoder encoder)
    : writer_(std::move(writer)), encoder_(std::move(encoder)) {}
McapRecorder::~McapRecorder() { (void)Finish(); }

Expected<std::unique_ptr<McapRecorder>> McapRecorder::Open(
    const std::string& path, McapWriterOptions mcap, BridgeOptions options, CameraInfo camera,
    std::vector<robot::SonarTransducer> sonar_layout, bool with_inputs) {
  if (auto ok = Validate(options); !ok) return tl::unexpected(ok.error());
  auto writer = McapWriter::Open(path, std::move(mcap));
  if (!writer) return tl::unexpected(writer.error());
  std::map<std::string_view, std::uint16_t> schema_ids;
  for (const Topic& t : Topics()) {
    if (!schema_ids.contains(t.schema_name)) {
      auto id = (*writer)->AddSchema(t.schema_name, "jsonschema", JsonSchema(t.schema_name));
      if (!id) return tl::unexpected(id.error());
      schema_ids[t.schema_name] = *id;
    }
    auto channel = (*writer)->AddChannel(schema_ids[t.schema_name], t.topic, "json");
    if (!channel) return tl::unexpected(channel.error());
    FLOORNAV_CHECK(*channel == t.id);  // channel ids follow Topics()
  }
  std::map<std::string_view, std::uint16_t> inputs;
  for (const InputTopic& t : with_inputs ? InputTopics() : std::vector<InputTopic>{}) {
    if (!schema_ids.contains(t.schema_name)) {
      auto id = (*writer)->AddSchema(t.schema_name, "jsonschema", InputSchema(t.schema_name));
      if (!id) return tl::unexpected(id.error());
      schema_ids[t.schema_name] = *id;
    }
    auto channel = (*writer)->AddChannel(schema_ids[t.schema_name], t.topic, "json");
    if (!channel) return tl::unexpected(channel.error());
    inputs[t.topic] = *channel;
  }
  auto recorder = std::unique_ptr<McapRecorder>(new McapRecorder(
      std::move(*writer), FrameEncoder(options, std::move(camera), std::move(sonar_layout))));
  recorder->input_channels_ = std::move(inputs);
  return recorder;
}

Expected<void> McapRecorder::WriteInput(std::string_view topic, double time_s,
                                        std::string_view payload) {
  const auto it = input_channels_.find(topic);
  if (it == input_channels_.end()) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "{}: the recorder was opened without its input channels", writer_->path());
  }
  return writer_->Write(it->second, ToNanoseconds(time_s), payload);
}

Expected<void> McapRecorder::RecordHeader(const robot::RecordingHeader& header) {
  std::lock_guard lock(mutex_);
  if (header_written_) {
    return MakeError(ErrorCode::kInvalidArgument, "{}: the header is already recorded",
                     writer_->path());
  }
  if (auto ok = WriteInput(kRecordingTopic, 0.0, robot::HeaderToJson(header)); !ok) return ok;
  header_written_ = true;
  return {};
}

Expected<void> McapRecorder::RecordInputs(robot::RecordedFrame frame, const cv::Mat& image,
                                          const cv::Mat& labels) {
  std::lock_guard lock(mutex_);
  if (!header_written_) {
    return MakeError(ErrorCode::kInvalidArgument, "{}: a frame before the recording's header",
                     writer_->path());
  }
  auto png = EncodePng(image);
  if (!png) return tl::unexpected(Annotate(png.error(), fmt::format("frame {}", frame.index)));
  if (auto ok = writer_->Write(kImageChannel, ToNanoseconds(frame.time_s),
                               EncodeCompressedImage(*png, "camera", frame.time_s, "png"));
      !ok)
    return ok;
  frame.image = std::string(kCameraImageTopic);
  frame.labels.clear();
  if (!labels.empty()) {
    auto labels_png = EncodePng(labels);
    if (!labels_png)
      return tl::unexpected(Annotate(labels_png.error(), fmt::format("frame {}", frame.index)));
    if (auto ok = WriteInput(kLabelsTopic, frame.time_s,
                             EncodeCompressedImage(*labels_png, "camera", frame.time_s, "png"));
        !ok)
      return ok;
    frame.labels = std::string(kLabelsTopic);
  }
  return WriteInput(kFrameTopic, frame.time_s, robot::FrameToJson(frame));
}

Expected<void> McapRecorder::Record(const RobotFrame& frame) {
  std::lock_guard lock(mutex_);
  // With the inputs, RecordInputs writes the camera view: the frame's PNG, once.
  const bool with_inputs = !input_channels_.empty();
  const auto wanted = [&](std::uint32_t c) { return !(with_inputs && c == kImageChannel); };
  for (const auto& m : encoder_.Encode(frame, wanted)) {
    if (auto ok = writer_->Write(static_cast<std::uint16_t>(m.channel), m.time_ns, m.payload);
        !ok) {
      return ok;
    }
  }
  return {};
}

Expected<void> McapRecorder::Finish() {
  std::lock_guard lock(mutex_);
  return writer_->Finish();
}

std::uint64_t McapRecorder::bytes_written() const {
  std::lock_guard lock(mutex_);
  return writer_->bytes_written();
}
std::uint64_t McapRecorder::message_count() const {
  std::lock_guard lock(mutex_);
  return writer_->message_count();
}

}  // namespace floornav::foxglove
