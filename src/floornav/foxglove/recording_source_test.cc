// RecordingSource on MCAP files written here, without the executable: the layout McapRecorder
// writes (one lossless /camera/image serves the viewer and the replay) and the first MCAP
// recordings' layout (PNG on /floornav/camera_raw beside a JPEG /camera/image).
#include "floornav/foxglove/recording_source.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "floornav/core/testing/test_support.h"
#include "floornav/foxglove/bridge.h"
#include "floornav/foxglove/encoders.h"
#include "floornav/foxglove/mcap_reader.h"
#include "floornav/foxglove/mcap_writer.h"
#include "floornav/foxglove/recording_channels.h"
#include "floornav/foxglove/schemas.h"
#include "floornav/sim/simulator.h"
#include "floornav/sim/world.h"

namespace floornav::foxglove {
namespace {

// A frame whose pixels a JPEG would change (noise), different for each index.
cv::Mat NoisyFrame(int index) {
  cv::Mat image(48, 64, CV_8UC3);
  cv::RNG rng(static_cast<std::uint64_t>(index) + 1);
  rng.fill(image, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(256));
  cv::circle(image, {10 + 5 * index, 20}, 6, cv::Scalar(0, 0, 255), -1);
  return image;
}

robot::RecordedFrame Line(int index) {
  robot::RecordedFrame line;
  line.index = index;
  line.time_s = 0.2 * (index + 1);
  line.odom_pose = Pose2{0.1 * index, 0.0, 0.0};
  line.sonar_ranges_m.assign(16, 2.0);
  return line;
}

// A header with the office simulator's camera (the reader checks the camera).
robot::RecordingHeader Header() {
  auto world = sim::LoadWorld("office");
  FLOORNAV_CHECK(world.has_value());
  const sim::Simulator simulator(std::move(*world), sim::SimulatorOptions{});
  robot::RecordingHeader header;
  header.world = "office";
  header.camera = simulator.TrueCamera();
  return header;
}

// Every frame's camera image as the source decodes it.
std::vector<cv::Mat> Cameras(const RecordingSource& source) {
  std::vector<cv::Mat> out;
  auto ok = source.ForEachFrame(
      [&](std::size_t, const robot::RecordedFrame&, const FrameImages& images) -> Expected<bool> {
        auto camera = images.Camera();
        if (!camera) return tl::unexpected(camera.error());
        out.push_back(*camera);
        return true;
      });
  EXPECT_TRUE(ok) << ok.error().ToString();
  return out;
}

bool SamePixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

TEST(McapRecordingSource, TheCameraViewIsTheLosslessFrameTheReplayReads) {
  testing::TempDir dir;
  const std::string path = dir.File("run.mcap");
  {
    auto recorder = McapRecorder::Open(path, {}, {}, CameraInfo{}, {}, /*with_inputs=*/true);
    ASSERT_TRUE(recorder) << recorder.error().ToString();
    ASSERT_TRUE((*recorder)->RecordHeader(Header()));
    for (int i = 0; i < 3; ++i) {
      RobotFrame view;
      view.time_s = Line(i).time_s;
      view.camera = NoisyFrame(i);
      ASSERT_TRUE((*recorder)->Record(view));
      ASSERT_TRUE((*recorder)->RecordInputs(Line(i), NoisyFrame(i), {}));
    }
    ASSERT_TRUE((*recorder)->Finish());
  }
  // One /camera/image per frame, PNG; no second copy of the frame.
  auto reader = McapReader::Open(path);
  ASSERT_TRUE(reader) << reader.error().ToString();
  std::map<std::string, int> images_per_topic;
  ASSERT_TRUE((*reader)->ForEachMessage([&](const McapMessage& m) {
    const std::string& topic = (*reader)->summary().channels.at(m.channel_id).topic;
    if (topic == kCameraImageTopic) {
      auto image = DecodeCompressedImage(m.data, topic);
      EXPECT_TRUE(image && image->format == "png");
    }
    ++images_per_topic[topic];
    return true;
  }));
  EXPECT_EQ(images_per_topic[std::string(kCameraImageTopic)], 3);
  EXPECT_FALSE(images_per_topic.contains(std::string(kLegacyRawImageTopic)));

  auto source = RecordingSource::Open(path);
  ASSERT_TRUE(source) << source.error().ToString();
  ASSERT_EQ((*source)->frames().size(), 3u);
  EXPECT_EQ((*source)->frames()[0].image, kCameraImageTopic);
  const auto cameras = Cameras(**source);
  ASSERT_EQ(cameras.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(SamePixels(cameras[i], NoisyFrame(i))) << i;
}

TEST(McapRecordingSource, ReadsTheFirstLayoutWithItsFramesOnCameraRaw) {
  testing::TempDir dir;
  const std::string path = dir.File("first.mcap");
  {
    auto writer = McapWriter::Open(path, {});
    ASSERT_TRUE(writer) << writer.error().ToString();
    auto image_schema =
        (*writer)->AddSchema(kCompressedImage, "jsonschema", JsonSchema(kCompressedImage));
    auto header_schema = (*writer)->AddSchema(kRecordingHeaderSchema, "jsonschema",
                                              InputSchema(kRecordingHeaderSchema));
    auto frame_schema =
        (*writer)->AddSchema(kRecordedFrameSchema, "jsonschema", InputSchema(kRecordedFrameSchema));
    ASSERT_TRUE(image_schema && header_schema && frame_schema);
    auto view = (*writer)->AddChannel(*image_schema, std::string(kCameraImageTopic), "json");
    auto header = (*writer)->AddChannel(*header_schema, std::string(kRecordingTopic), "json");
    auto raw = (*writer)->AddChannel(*image_schema, std::string(kLegacyRawImageTopic), "json");
    auto frame = (*writer)->AddChannel(*frame_schema, std::string(kFrameTopic), "json");
    ASSERT_TRUE(view && header && raw && frame);
    ASSERT_TRUE((*writer)->Write(*header, 0, robot::HeaderToJson(Header())));
    for (int i = 0; i < 2; ++i) {
      robot::RecordedFrame line = Line(i);
      const std::uint64_t t = ToNanoseconds(line.time_s);
      ASSERT_TRUE((*writer)->Write(
          *view, t, EncodeCompressedImage(*EncodeJpeg(NoisyFrame(i), 80), "camera", line.time_s)));
      ASSERT_TRUE((*writer)->Write(
          *raw, t, EncodeCompressedImage(*EncodePng(NoisyFrame(i)), "camera", line.time_s, "png")));
      line.image = std::string(kLegacyRawImageTopic);
      ASSERT_TRUE((*writer)->Write(*frame, t, robot::FrameToJson(line)));
    }
    ASSERT_TRUE((*writer)->Finish());
  }
  auto source = RecordingSource::Open(path);
  ASSERT_TRUE(source) << source.error().ToString();
  ASSERT_EQ((*source)->frames().size(), 2u);
  const auto cameras = Cameras(**source);
  ASSERT_EQ(cameras.size(), 2u);
  for (int i = 0; i < 2; ++i) EXPECT_TRUE(SamePixels(cameras[i], NoisyFrame(i))) << i;
}

}  // namespace
}  // namespace floornav::foxglove
