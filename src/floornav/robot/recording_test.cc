#include "floornav/robot/recording.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "floornav/camera/testing/synthetic_floor.h"
#include "floornav/core/check.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::robot {
namespace {

using ::testing::HasSubstr;

// A valid floor camera (the synthetic mount of the camera tests) for the headers.
camera::FloorCamera TestCamera() {
  const camera::testing::SyntheticMount mount;
  auto cam = camera::MakeFloorCamera(mount.width_px, mount.height_px,
                                     camera::testing::TrueHImageBase(mount), Pose2{});
  FLOORNAV_CHECK(cam.has_value());
  return *cam;
}

TEST(RecordingTest, WriteThenReadRoundTrips) {
  floornav::testing::TempDir dir;
  RecordingHeader h;
  h.world = "office";
  h.camera = TestCamera();
  h.sonar_poses = {{0.1, 0.2, 0.3}};
  auto w = RecordingWriter::Create(dir.File("rec"), h);
  ASSERT_TRUE(w) << w.error().ToString();
  for (int i = 0; i < 3; ++i) {
    RecordedFrame f;
    f.index = i;
    f.time_s = 0.1 * i;
    f.true_pose = Pose2{1.0 + i, 2.0, 0.5};
    f.odom_pose = {0.01 * i, 0, 0};
    f.sonar_ranges_m = {1.0, 2.5};
    f.image = RecordingWriter::FramePath(i);
    f.labels = RecordingWriter::LabelPath(i);
    if (i > 0) f.command = std::make_pair(0.3, -0.1 * i);
    ASSERT_TRUE(w->Append(f));
  }
  auto r = ReadRecording(dir.File("rec"));
  ASSERT_TRUE(r) << r.error().ToString();
  EXPECT_EQ(r->header.world, "office");
  EXPECT_LT((r->header.camera.H_image_floor - h.camera.H_image_floor).norm(), 1e-9);
  ASSERT_EQ(r->frames.size(), 3u);
  EXPECT_EQ(r->frames[2].image, "frames/000002.png");
  EXPECT_EQ(*r->frames[2].true_pose, (Pose2{3.0, 2.0, 0.5}));
  EXPECT_EQ(r->frames[1].sonar_ranges_m[1], 2.5);
  EXPECT_EQ(r->header.sonar_poses[0], (Pose2{0.1, 0.2, 0.3}));
  EXPECT_FALSE(r->frames[0].command);  // older recordings have no commands
  ASSERT_TRUE(r->frames[2].command);
  EXPECT_EQ(*r->frames[2].command, std::make_pair(0.3, -0.2));
}

// A recording folder whose frames.jsonl holds exactly `lines`, read back.
Expected<Recording> ReadWithFrameLines(const floornav::testing::TempDir& dir,
                                       const std::string& lines) {
  RecordingHeader h;
  h.camera = TestCamera();
  if (auto w = RecordingWriter::Create(dir.File("rec"), h); !w) return tl::unexpected(w.error());
  std::ofstream(dir.File("rec/frames.jsonl")) << lines;
  return ReadRecording(dir.File("rec"));
}

TEST(RecordingTest, ACommandOfTheWrongShapeIsAParseError) {
  floornav::testing::TempDir dir;
  auto r = ReadWithFrameLines(
      dir, R"({"index":0,"time_s":0,"odom_pose":[0,0,0],"sonar_ranges_m":[],"image":"a.png",)"
           R"("command":[0.2]})"
           "\n");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kParse);
  EXPECT_THAT(r.error().message, HasSubstr("command"));
}

TEST(RecordingTest, BadFrameLinesNameFileLineAndKey) {
  floornav::testing::TempDir dir;
  auto r = ReadWithFrameLines(
      dir, R"({"index":0,"time_s":0,"odom_pose":[0,0,0],"sonar_ranges_m":[],"image":"a.png"})"
           "\n"
           R"({"index":1,"time_s":0.1,"sonar_ranges_m":[],"image":"b.png"})"
           "\n");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kParse);
  EXPECT_THAT(r.error().message, HasSubstr("frames.jsonl:2"));
  EXPECT_THAT(r.error().message, HasSubstr("odom_pose"));
}

// One frame line with `field` (a JSON member text) replacing the default of that key.
std::string FrameLineWith(const std::string& key, const std::string& value) {
  std::map<std::string, std::string> fields = {{"index", "0"},
                                               {"time_s", "0"},
                                               {"odom_pose", "[0,0,0]"},
                                               {"sonar_ranges_m", "[]"},
                                               {"image", "\"frames/000000.png\""}};
  fields[key] = value;
  std::string line = "{";
  for (const auto& [k, v] : fields) line += (line.size() > 1 ? "," : "") + ("\"" + k + "\":" + v);
  return line + "}\n";
}

TEST(RecordingTest, ValuesOutsideTheLimitsAreParseErrorsNamingTheKey) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"index", "1e300"},                    // would overflow the int cast
      {"index", "-1"},                       // negative frame number
      {"collisions", "3e9"},                 // would overflow the int cast
      {"time_s", "1e30"},                    // beyond limits::kMaxTimeS
      {"odom_pose", "[1e12,0,0]"},           // beyond limits::kMaxCoordinateM
      {"odom_pose", "[0,0,1e9]"},            // beyond limits::kMaxYawRad
      {"sonar_ranges_m", "[1e7]"},           // beyond limits::kMaxRangeM
      {"image", "\"../../etc/passwd\""},     // leaves the recording folder
      {"image", "\"/etc/passwd\""},          // absolute
      {"labels", "\"frames/../../x.png\""},  // leaves the recording folder
  };
  for (const auto& [key, value] : bad) {
    floornav::testing::TempDir dir;
    auto r = ReadWithFrameLines(dir, FrameLineWith(key, value));
    ASSERT_FALSE(r) << key << " = " << value;
    EXPECT_EQ(r.error().code, ErrorCode::kParse) << key;
    EXPECT_THAT(r.error().message, HasSubstr("frames.jsonl:1")) << key;
    EXPECT_THAT(r.error().message, HasSubstr(key)) << r.error().message;
  }
  std::string many = "[";
  for (int i = 0; i < 65; ++i) many += (i ? ",1" : "1");
  floornav::testing::TempDir dir;
  auto r = ReadWithFrameLines(dir, FrameLineWith("sonar_ranges_m", many + "]"));
  ASSERT_FALSE(r);
  EXPECT_THAT(r.error().message, HasSubstr("limit of 64"));
}

TEST(RecordingTest, AHeaderOutsideTheLimitsIsAParseError) {
  RecordingHeader h;
  h.camera = TestCamera();
  const std::string good = HeaderToJson(h);
  ASSERT_TRUE(HeaderFromJson(good, "rec.json"))
      << HeaderFromJson(good, "rec.json").error().ToString();
  auto with = [&](const std::string& from, const std::string& to) {
    std::string text = good;
    const auto at = text.find(from);
    FLOORNAV_CHECK(at != std::string::npos);
    return text.replace(at, from.size(), to);
  };
  auto wide = HeaderFromJson(with("\"width_px\": ", "\"width_px\": 1e12, \"x\": "), "rec.json");
  ASSERT_FALSE(wide);
  EXPECT_THAT(wide.error().message, HasSubstr("width_px"));
  auto far = HeaderFromJson(with("\"sonar_max_range_m\": 5.0", "\"sonar_max_range_m\": 1e300"),
                            "rec.json");
  ASSERT_FALSE(far);
  EXPECT_THAT(far.error().message, HasSubstr("sonar_max_range_m"));
}

TEST(RecordingTest, AppendedFramesAreReadableWhileTheWriterIsOpen) {
  floornav::testing::TempDir dir;
  RecordingHeader h;
  h.camera = TestCamera();
  auto w = RecordingWriter::Create(dir.File("rec"), h);
  ASSERT_TRUE(w) << w.error().ToString();
  for (int i = 0; i < 200; ++i) {
    RecordedFrame f;
    f.index = i;
    f.time_s = 0.1 * i;
    f.image = RecordingWriter::FramePath(i);
    ASSERT_TRUE(w->Append(f));
    if (i == 9 || i == 199) {
      auto r = ReadRecording(dir.File("rec"));
      ASSERT_TRUE(r) << r.error().ToString();
      ASSERT_EQ(r->frames.size(), static_cast<std::size_t>(i + 1));
      EXPECT_EQ(r->frames.back().index, i);
    }
  }
  EXPECT_TRUE(w->Close());
  EXPECT_TRUE(w->Close());  // idempotent
  EXPECT_FALSE(w->Append(RecordedFrame{}));
  auto r = ReadRecording(dir.File("rec"));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->frames.size(), 200u);
}

TEST(RecordingTest, AnUnterminatedLastLineIsNotAFrame) {
  floornav::testing::TempDir dir;
  RecordingHeader h;
  h.camera = TestCamera();
  {
    auto w = RecordingWriter::Create(dir.File("rec"), h);
    ASSERT_TRUE(w);
    RecordedFrame f;
    f.image = RecordingWriter::FramePath(0);
    ASSERT_TRUE(w->Append(f));
  }
  // A crash in the middle of the next line's write.
  std::ofstream(dir.File("rec/frames.jsonl"), std::ios::app) << R"({"index":1,"time_s":0.1,"odo)";
  auto r = ReadRecording(dir.File("rec"));
  ASSERT_TRUE(r) << r.error().ToString();
  EXPECT_EQ(r->frames.size(), 1u);
}

TEST(RecordingTest, MissingFolderIsNotFound) {
  auto r = ReadRecording("no/such/recording");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kNotFound);
}

}  // namespace
}  // namespace floornav::robot
