// `floornav mission --mcap`, `floornav record --mcap`, and `floornav replay` / `floornav map` on
// the MCAP files, through the executable: the files read back with floornav's reader (and by
// @mcap/core in mcap_node_test: they are left in FLOORNAV_MCAP_TEST_DIR), the replay of the MCAP
// recording against the replay of the folder recording of the same run, damaged files.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"
#include "floornav/foxglove/bridge.h"
#include "floornav/foxglove/mcap_reader.h"
#include "floornav/foxglove/recording_channels.h"
#include "floornav/foxglove/recording_source.h"

namespace floornav::foxglove {
namespace {

namespace fs = std::filesystem;
using app::testing::ReadJson;
using app::testing::ReadTextFile;
using app::testing::RunFloornav;
using ::testing::HasSubstr;

std::size_t LineCount(const std::string& path) {
  std::ifstream in(path);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

// Messages per topic, read with floornav's reader after its full check.
std::map<std::string, std::size_t> TopicCounts(const std::string& path) {
  auto reader = McapReader::Open(path);
  EXPECT_TRUE(reader) << reader.error().ToString();
  if (!reader) return {};
  auto verified = (*reader)->Verify();
  EXPECT_TRUE(verified) << verified.error().ToString();
  std::map<std::string, std::size_t> counts;
  const auto& channels = (*reader)->summary().channels;
  EXPECT_TRUE((*reader)->ForEachMessage([&](const McapMessage& m) {
    ++counts[channels.at(m.channel_id).topic];
    return true;
  }));
  return counts;
}

void CopyPrefix(const std::string& from, const std::string& to, double fraction) {
  std::ifstream in(from, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(to, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size() * fraction));
}

// One short mission (a few seconds), recorded as a folder and as MCAP, for all tests below. Its
// robot is p2os-sim: the P2OS driver's sonar layout, not the configuration's, is the
// recording's.
// (The checks are grouped in two cases: each case runs in its own process, with its own mission.)
class McapMission : public ::testing::Test {
 public:
  static void SetUpTestSuite() {
    dir_ = new floornav::testing::TempDir();
    result_ = new app::testing::CliResult(
        RunFloornav(FLOORNAV_EXE,
                    "mission --robot p2os-sim --world office --goal 6,7.5 --no-kidnap "
                    "--no-progress --timeout 60 "
                    "--out " +
                        dir_->File("out") + " --record " + Folder() + " --mcap " + Mcap()));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete dir_;
  }
  // In the test's own folder: the cases run in parallel processes, each with its mission.
  static std::string Mcap() { return dir_->File("mission.mcap"); }
  static std::string Folder() { return dir_->File("rec"); }
  static floornav::testing::TempDir* dir_;
  static app::testing::CliResult* result_;
};
floornav::testing::TempDir* McapMission::dir_ = nullptr;
app::testing::CliResult* McapMission::result_ = nullptr;

void TheMcapRecordingHoldsTheFolderRecordingsLines();
void ReplayAndMapFromMcapGiveTheFolderRecordingsMap();
void BadInputsAreErrorsNamingTheFileTheRecordAndTheLimit();

TEST_F(McapMission, WritesEveryChannelAndReplaysLikeTheFolderRecording) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err;
  EXPECT_FALSE(fs::exists(Mcap() + ".part"));  // renamed into place when finished
  const auto counts = TopicCounts(Mcap());
  const std::size_t frames = LineCount(Folder() + "/frames.jsonl");
  ASSERT_GT(frames, 20u);
  EXPECT_EQ(counts.at(std::string(kFrameTopic)), frames);
  EXPECT_FALSE(counts.contains(std::string(kLegacyRawImageTopic)));  // the view carries the PNG
  EXPECT_EQ(counts.at(std::string(kRecordingTopic)), 1u);
  EXPECT_FALSE(counts.contains(std::string(kLabelsTopic)));  // a mission has no labels
  EXPECT_EQ(counts.at("/camera/image"), frames);
  EXPECT_EQ(counts.at("/camera/floor_mask"), frames);
  for (const char* topic : {"/map", "/tf", "/sonar", "/plan", "/trajectory", "/status",
                            "/camera/calibration", "/planner/grown", "/planner/graph"})
    EXPECT_GT(counts.count(topic) ? counts.at(topic) : 0u, 0u) << topic;
  const nlohmann::json report = ReadJson(dir_->File("out/report.json"));
  EXPECT_THAT(report["notes"].dump(),
              HasSubstr("recorded " + std::to_string(frames) + " frames in " + Mcap()));
  TheMcapRecordingHoldsTheFolderRecordingsLines();
  ReplayAndMapFromMcapGiveTheFolderRecordingsMap();
  // For @mcap/core (mcap_node_test), put in place whole.
  fs::create_directories(FLOORNAV_MCAP_TEST_DIR);
  const fs::path kept = fs::path(FLOORNAV_MCAP_TEST_DIR) / "mission_cli.mcap";
  fs::copy_file(Mcap(), kept.string() + ".copying", fs::copy_options::overwrite_existing);
  fs::rename(kept.string() + ".copying", kept);
}

void TheMcapRecordingHoldsTheFolderRecordingsLines() {
  auto Mcap = McapMission::Mcap;
  auto Folder = McapMission::Folder;
  auto mcap = RecordingSource::Open(Mcap());
  ASSERT_TRUE(mcap) << mcap.error().ToString();
  auto folder = RecordingSource::Open(Folder());
  ASSERT_TRUE(folder) << folder.error().ToString();
  EXPECT_EQ((*mcap)->kind(), "mcap");
  EXPECT_EQ(robot::HeaderToJson((*mcap)->header()), robot::HeaderToJson((*folder)->header()));
  ASSERT_EQ((*mcap)->frames().size(), (*folder)->frames().size());
  for (std::size_t i = 0; i < (*mcap)->frames().size(); ++i) {
    robot::RecordedFrame a = (*mcap)->frames()[i], b = (*folder)->frames()[i];
    EXPECT_EQ(a.image, kCameraImageTopic);
    a.image = b.image;
    EXPECT_EQ(robot::FrameToJson(a), robot::FrameToJson(b)) << i;
  }
  // The pixels are the folder's PNGs, exactly.
  std::vector<cv::Mat> first;
  ASSERT_TRUE((*folder)->ForEachFrame(
      [&](std::size_t, const robot::RecordedFrame&, const FrameImages& im) -> Expected<bool> {
        first.push_back(*im.Camera());
        return first.size() < 3;
      }));
  std::size_t k = 0;
  ASSERT_TRUE((*mcap)->ForEachFrame(
      [&](std::size_t, const robot::RecordedFrame&, const FrameImages& im) -> Expected<bool> {
        auto image = im.Camera();
        EXPECT_TRUE(image) << image.error().ToString();
        EXPECT_EQ(cv::norm(*image, first[k], cv::NORM_INF), 0.0) << k;
        return ++k < first.size();
      }));
  EXPECT_EQ(k, first.size());
}

void ReplayAndMapFromMcapGiveTheFolderRecordingsMap() {
  auto* dir_ = McapMission::dir_;
  auto Mcap = McapMission::Mcap;
  auto Folder = McapMission::Folder;
  std::map<std::string, std::string> out;
  for (const auto& [name, input] : {std::pair{"folder", Folder()}, std::pair{"mcap", Mcap()}}) {
    const std::string replay = dir_->File(std::string("replay-") + name);
    auto r = RunFloornav(
        FLOORNAV_EXE, "replay --no-progress --recording " + input + " --goal 6,0 --out " + replay);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json summary = ReadJson(replay + "/replay.json");
    EXPECT_EQ(summary["format"], name);
    EXPECT_EQ(summary["frames"].get<std::size_t>(), LineCount(Folder() + "/frames.jsonl"));
    out[std::string(name) + " map"] = ReadTextFile(replay + "/map.pgm");
    out[std::string(name) + " commands"] = ReadTextFile(replay + "/commands.csv");
    const std::string map = dir_->File(std::string("map-") + name + ".yaml");
    auto m = RunFloornav(FLOORNAV_EXE, "--json map --recording " + input + " -o " + map);
    ASSERT_EQ(m.exit_code, 0) << m.err;
    out[std::string(name) + " votes"] =
        ReadTextFile(dir_->File(std::string("map-") + name + ".pgm"));
  }
  for (const char* what : {"map", "commands", "votes"}) {
    const std::string a = out[std::string("folder ") + what], b = out[std::string("mcap ") + what];
    EXPECT_FALSE(a.empty()) << what;
    EXPECT_TRUE(a == b) << what << " differs between the folder and the MCAP replay";
  }
}

TEST_F(McapMission, KilledAndDamagedFilesAreReadOrRefusedClearly) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err;
  // What a killed writer leaves: PATH.part without summary and footer, cut anywhere.
  const std::string part = dir_->File("killed.mcap.part");
  CopyPrefix(Mcap(), part, 0.5);
  auto source = RecordingSource::Open(part);
  ASSERT_TRUE(source) << source.error().ToString();
  EXPECT_EQ(source->get()->kind(), "unfinished mcap");
  const std::size_t all = LineCount(Folder() + "/frames.jsonl");
  EXPECT_GT((*source)->frames().size(), 0u);
  EXPECT_LT((*source)->frames().size(), all);
  auto r = RunFloornav(FLOORNAV_EXE, "replay --no-progress --recording " + part + " --out " +
                                         dir_->File("replay-killed"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  // The same bytes without the .part name are a damaged finished file: an error, not a guess.
  const std::string cut = dir_->File("cut.mcap");
  CopyPrefix(Mcap(), cut, 0.5);
  auto e = RunFloornav(FLOORNAV_EXE, "replay --no-progress --recording " + cut + " --out " +
                                         dir_->File("replay-cut"));
  EXPECT_EQ(e.exit_code, 1);
  EXPECT_THAT(e.err, HasSubstr(cut));
  EXPECT_THAT(e.err, HasSubstr("unfinished"));
  BadInputsAreErrorsNamingTheFileTheRecordAndTheLimit();
}

void BadInputsAreErrorsNamingTheFileTheRecordAndTheLimit() {
  auto* dir_ = McapMission::dir_;
  auto Mcap = McapMission::Mcap;
  auto limited = RecordingSource::Open(Mcap(), {.max_frames = 5});
  ASSERT_FALSE(limited);
  EXPECT_THAT(limited.error().message, HasSubstr(Mcap()));
  EXPECT_THAT(limited.error().message, HasSubstr("/floornav/frame message 5"));
  EXPECT_THAT(limited.error().message, HasSubstr("limit of 5 frames"));
  auto small = RecordingSource::Open(Mcap(), {.max_frame_json_bytes = 64});
  ASSERT_FALSE(small);
  EXPECT_THAT(small.error().message, HasSubstr("/floornav/recording message 0"));
  EXPECT_THAT(small.error().message, HasSubstr("exceed the limit of 64"));

  const std::string text = dir_->File("not.mcap");
  std::ofstream(text) << "hello";
  auto r = RunFloornav(FLOORNAV_EXE, "map --recording " + text + " -o " + dir_->File("m.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr(text));
  EXPECT_THAT(r.err, HasSubstr("neither a recording folder nor an MCAP file"));

  // A view-only MCAP file (no inputs) says what it lacks.
  const std::string view = dir_->File("view.mcap");
  {
    auto recorder = McapRecorder::Open(view, {}, {}, CameraInfo{}, {});
    ASSERT_TRUE(recorder);
    ASSERT_TRUE((*recorder)->Finish());
  }
  auto v = RunFloornav(FLOORNAV_EXE, "replay --recording " + view + " --out " + dir_->File("v"));
  EXPECT_EQ(v.exit_code, 1);
  EXPECT_THAT(v.err, HasSubstr(view));
  EXPECT_THAT(v.err, HasSubstr("not recorded with its inputs"));

  // A flipped byte inside a chunk: its CRC, with the file and the chunk's offset.
  const std::string flipped = dir_->File("flipped.mcap");
  fs::copy_file(Mcap(), flipped);
  {
    std::fstream f(flipped, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(flipped) / 3));
    f.put('\x5a');
  }
  auto c = RunFloornav(FLOORNAV_EXE,
                       "replay --no-progress --recording " + flipped + " --out " + dir_->File("c"));
  EXPECT_EQ(c.exit_code, 1);
  EXPECT_THAT(c.err, HasSubstr(flipped));
}

TEST(McapRecordCli, RecordsTheRunWithItsLabelsAndMapsLikeTheFolder) {
  floornav::testing::TempDir dir;
  fs::create_directories(FLOORNAV_MCAP_TEST_DIR);
  const std::string mcap = (fs::path(FLOORNAV_MCAP_TEST_DIR) / "record_cli.mcap").string();
  auto r = RunFloornav(FLOORNAV_EXE, "record --world office --path 3,7.5 --every 4 --out " +
                                         dir.File("rec") + " --mcap " + mcap);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto counts = TopicCounts(mcap);
  const std::size_t frames = LineCount(dir.File("rec/frames.jsonl"));
  ASSERT_GT(frames, 2u);
  EXPECT_EQ(counts.at(std::string(kLabelsTopic)), frames);
  EXPECT_EQ(counts.at("/camera/floor_mask"), frames);
  EXPECT_FALSE(counts.contains("/map"));  // no navigator, no map
  for (const char* input : {"rec", "mcap"}) {
    const std::string in = std::string(input) == "rec" ? dir.File("rec") : mcap;
    auto m =
        RunFloornav(FLOORNAV_EXE, "map --recording " + in + " --use-labels --use-truth-pose -o " +
                                      dir.File(std::string(input) + ".yaml"));
    ASSERT_EQ(m.exit_code, 0) << m.err;
  }
  EXPECT_EQ(ReadTextFile(dir.File("rec.pgm")), ReadTextFile(dir.File("mcap.pgm")));
  auto only = RunFloornav(FLOORNAV_EXE, "record --world office --path 3,7.5");
  EXPECT_EQ(only.exit_code, 2);
  EXPECT_THAT(only.err, HasSubstr("--mcap"));
}

}  // namespace
}  // namespace floornav::foxglove
