// Recording cost per camera frame at 768x512, on one core: MCAP (JPEG quality 80, the map as a
// foxglove.Grid, zstd chunks) against the folder recording's PNG frame written atomically.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "floornav/core/file_util.h"
#include "floornav/core/image_io.h"
#include "floornav/core/testing/test_support.h"
#include "floornav/foxglove/bridge.h"
#include "floornav/foxglove/encoders.h"
#include "floornav/foxglove/mcap_writer.h"
#include "floornav/foxglove/schemas.h"
#include "floornav/nav/navigator.h"
#include "floornav/sim/camera_model.h"
#include "floornav/sim/simulator.h"
#include "floornav/sim/world.h"

namespace floornav::foxglove {
namespace {

// Rendered office frames, the robot turning in place (real images: JPEG and PNG sizes depend
// on content). More distinct frames than a chunk holds, so zstd cannot match whole frames.
const cv::Mat& OfficeFrame(int i) {
  static const std::vector<cv::Mat> frames = [] {
    auto world = sim::LoadWorld("office");
    FLOORNAV_CHECK(world.has_value());
    sim::Simulator simulator(std::move(*world), sim::SimulatorOptions{});
    (void)simulator.SetVelocity(0.0, 0.5);
    std::vector<cv::Mat> out;
    for (int k = 0; k < 40; ++k) {
      simulator.Step(FromSeconds(0.2));
      auto captured = simulator.Capture();
      FLOORNAV_CHECK(captured.has_value());
      out.push_back(captured->bgr.clone());
    }
    return out;
  }();
  return frames[static_cast<std::size_t>(i) % frames.size()];
}

// A 20 m x 15 m map at 5 cm, a third known.
mapping::OccupancyGrid OfficeSizedMap() {
  mapping::GridGeometry g;
  g.width = 400;
  g.height = 300;
  g.resolution_m = 0.05;
  mapping::OccupancyGrid grid(g);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width / 3; ++x) {
      grid.set(
          x, y,
          (x % 40 == 0 || y % 50 == 0) ? mapping::CellState::kOccupied : mapping::CellState::kFree);
    }
  }
  return grid;
}

void BM_McapFrameAndMap(benchmark::State& state) {
  cv::setNumThreads(1);
  const mapping::OccupancyGrid map = OfficeSizedMap();
  testing::TempDir dir;
  auto writer = McapWriter::Open(dir.File("bench.mcap"));
  FLOORNAV_CHECK(writer.has_value());
  const auto image_schema =
      *(*writer)->AddSchema(kCompressedImage, "jsonschema", JsonSchema(kCompressedImage));
  const auto grid_schema = *(*writer)->AddSchema(kGrid, "jsonschema", JsonSchema(kGrid));
  const auto image = *(*writer)->AddChannel(image_schema, "/camera/image", "json");
  const auto grid = *(*writer)->AddChannel(grid_schema, "/map", "json");
  double t = 0;
  int i = 0;
  for (auto _ : state) {
    t += 0.2;
    auto jpeg = EncodeJpeg(OfficeFrame(i++), 80);
    FLOORNAV_CHECK((*writer)
                       ->Write(image, ToNanoseconds(t), EncodeCompressedImage(*jpeg, "camera", t))
                       .has_value());
    FLOORNAV_CHECK((*writer)->Write(grid, ToNanoseconds(t), EncodeGrid(map, t)).has_value());
  }
  FLOORNAV_CHECK((*writer)->Finish().has_value());
  const double bytes = static_cast<double>(std::filesystem::file_size(dir.File("bench.mcap")));
  state.counters["bytes_per_frame"] = bytes / static_cast<double>(state.iterations());
}
BENCHMARK(BM_McapFrameAndMap)->Name("record_frame_768x512")->Unit(benchmark::kMillisecond);

// The peer: the folder recording's frame, a PNG written atomically (temporary file, fsync,
// rename).
void BM_PngFolderFrame(benchmark::State& state) {
  cv::setNumThreads(1);
  testing::TempDir dir;
  int i = 0;
  double bytes = 0;
  for (auto _ : state) {
    const std::string path = dir.File("frame_" + std::to_string(i % 16) + ".png");
    FLOORNAV_CHECK(WriteImageAtomic(path, OfficeFrame(i++)).has_value());
    state.PauseTiming();
    bytes += static_cast<double>(std::filesystem::file_size(path));
    state.ResumeTiming();
  }
  state.counters["bytes_per_frame"] = bytes / static_cast<double>(state.iterations());
}
BENCHMARK(BM_PngFolderFrame)->Name("record_frame_768x512.peer")->Unit(benchmark::kMillisecond);

// What `mission --mcap` writes per camera frame on the loop's thread: the frame as PNG (the
// camera view and the replay's input at once) and its line, the view channels (the floor mask
// as a 1-bit PNG, the map every other frame, the pose, plan and status); against the folder
// recording's frame (its peer).
void BM_McapReplayableFrame(benchmark::State& state) {
  cv::setNumThreads(1);
  auto world = sim::LoadWorld("office");
  FLOORNAV_CHECK(world.has_value());
  sim::Simulator simulator(std::move(*world), sim::SimulatorOptions{});
  auto info = MakeCameraInfo(simulator.TrueCamera(),
                             sim::CameraMatrix(simulator.options().camera.intrinsics));
  FLOORNAV_CHECK(info.has_value());
  testing::TempDir dir;
  auto recorder = McapRecorder::Open(dir.File("bench.mcap"), {}, {}, *info, simulator.SonarLayout(),
                                     /*with_inputs=*/true);
  FLOORNAV_CHECK(recorder.has_value());
  FLOORNAV_CHECK((*recorder)->RecordHeader({}).has_value());
  const mapping::OccupancyGrid map = OfficeSizedMap();
  double t = 0;
  int i = 0;
  for (auto _ : state) {
    t += 0.2;
    const cv::Mat& image = OfficeFrame(i);
    RobotFrame view;
    view.time_s = t;
    view.camera = image;
    cv::Mat gray;
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
    cv::compare(gray, 100, view.floor_mask, cv::CMP_GT);  // a stand-in floor mask
    if (i % 2 == 0) view.map = map;
    view.path = {{0, 0}, {1, 1}, {2, 1}};
    view.mode = "goto";
    view.status_text = "driving";
    FLOORNAV_CHECK((*recorder)->Record(view).has_value());
    robot::RecordedFrame line;
    line.index = i++;
    line.time_s = t;
    line.sonar_ranges_m.assign(16, 2.5);
    line.command = std::make_pair(0.3, 0.1);
    FLOORNAV_CHECK((*recorder)->RecordInputs(line, image, {}).has_value());
  }
  FLOORNAV_CHECK((*recorder)->Finish().has_value());
  const double bytes = static_cast<double>(std::filesystem::file_size(dir.File("bench.mcap")));
  state.counters["bytes_per_frame"] = bytes / static_cast<double>(state.iterations());
}
BENCHMARK(BM_McapReplayableFrame)
    ->Name("record_replayable_frame_768x512")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PngFolderFrame)
    ->Name("record_replayable_frame_768x512.peer")
    ->Unit(benchmark::kMillisecond);

// The JPEG alone (the live server's cost per camera frame and channel).
void BM_JpegFrame(benchmark::State& state) {
  cv::setNumThreads(1);
  double bytes = 0;
  int i = 0;
  for (auto _ : state) {
    auto jpeg = EncodeJpeg(OfficeFrame(i++), 80);
    bytes += static_cast<double>(jpeg->size());
  }
  state.counters["jpeg_bytes"] = bytes / static_cast<double>(state.iterations());
}
BENCHMARK(BM_JpegFrame)->Name("jpeg_768x512_q80")->Unit(benchmark::kMillisecond);

// What the live server costs the control loop: one 10 Hz navigator cycle on the simulator (a
// camera frame every other cycle), and the same cycle plus the bridge's share on the loop's
// thread (FrameFromNavigator, the map every fifth cycle, Submit). Encoding and sending happen
// on the bridge's own thread (here without subscribers: the CPU column is the loop thread's).
void NavigatorCycles(benchmark::State& state, bool with_bridge) {
  cv::setNumThreads(1);
  auto world = sim::LoadWorld("office");
  FLOORNAV_CHECK(world.has_value());
  sim::Simulator simulator(std::move(*world), sim::SimulatorOptions{});
  nav::Navigator navigator(simulator.TrueCamera(), nav::NavigatorOptions{},
                           simulator.SonarLayout());
  navigator.SetPose(simulator.TruePose());
  navigator.Explore();
  std::unique_ptr<FoxgloveBridge> bridge;
  if (with_bridge) {
    auto info = MakeCameraInfo(simulator.TrueCamera(),
                               sim::CameraMatrix(simulator.options().camera.intrinsics));
    WsServerOptions server;
    server.port = 0;
    auto started = FoxgloveBridge::Start({}, server, *info, simulator.SonarLayout(), {});
    FLOORNAV_CHECK(started.has_value());
    bridge = std::move(*started);
  }
  int i = 0;
  for (auto _ : state) {
    simulator.Step(FromSeconds(0.1));
    nav::SensorInputs inputs;
    inputs.now = simulator.Now();
    inputs.odometry = *simulator.ReadOdometry();
    auto sonar = simulator.ReadSonar();
    if (sonar) inputs.sonar = *sonar;
    const bool new_frame = i % 2 == 0;
    if (new_frame) inputs.frame = *simulator.Capture();
    const auto command = navigator.Update(inputs);
    (void)simulator.SetVelocity(command.linear_mps, command.angular_radps);
    if (bridge) {
      bridge->Submit(FrameFromNavigator(navigator, simulator.TimeS(), new_frame, i % 5 == 0,
                                        sonar ? std::optional(*sonar) : std::nullopt));
    }
    ++i;
  }
}
void BM_NavigatorCycle(benchmark::State& state) { NavigatorCycles(state, false); }
void BM_NavigatorCycleWithBridge(benchmark::State& state) { NavigatorCycles(state, true); }
BENCHMARK(BM_NavigatorCycleWithBridge)->Name("cycle_with_foxglove")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NavigatorCycle)->Name("cycle_with_foxglove.peer")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace floornav::foxglove
