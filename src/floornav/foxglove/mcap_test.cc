#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "floornav/core/file_util.h"
#include "floornav/core/testing/test_support.h"
#include "floornav/foxglove/internal/mcap_bytes.h"
#include "floornav/foxglove/mcap_reader.h"
#include "floornav/foxglove/mcap_writer.h"

namespace floornav::foxglove {
namespace {

namespace fs = std::filesystem;

// Files kept for the @mcap/core test (node/mcap.test.mjs), which reads every one of them.
std::string KeptFile(const std::string& name) {
  fs::create_directories(FLOORNAV_MCAP_TEST_DIR);
  return (fs::path(FLOORNAV_MCAP_TEST_DIR) / name).string();
}

struct Written {
  std::uint64_t messages = 0;
  std::map<std::uint16_t, std::uint64_t> per_channel;
};

// Two channels, a few hundred messages of varied sizes over several chunks.
Written WriteSample(const std::string& path, McapWriterOptions options) {
  auto writer = McapWriter::Open(path, options);
  EXPECT_TRUE(writer) << writer.error().ToString();
  auto schema = (*writer)->AddSchema("floornav.Test", "jsonschema", R"({"type":"object"})");
  EXPECT_TRUE(schema);
  auto a = (*writer)->AddChannel(*schema, "/a", "json", {{"k", "v"}});
  auto b = (*writer)->AddChannel(*schema, "/b", "json");
  EXPECT_TRUE(a && b);
  Written w;
  for (int i = 0; i < 300; ++i) {
    const auto channel = i % 3 == 0 ? *b : *a;
    const std::string payload = fmt::format(
        R"({{"i":{},"pad":"{}"}})", i, std::string(static_cast<std::size_t>(i * 37 % 4000), 'x'));
    EXPECT_TRUE((*writer)->Write(channel, 1'000'000'000ull + i * 100'000'000ull, payload));
    ++w.messages;
    ++w.per_channel[channel];
  }
  EXPECT_TRUE((*writer)->Finish());
  return w;
}

class McapRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(McapRoundTrip, WritesAnIndexedFileThatReadsBack) {
  McapWriterOptions options;
  options.compression = GetParam();
  options.chunk_bytes = 64 * 1024;
  const std::string name = GetParam().empty() ? "none" : GetParam();
  const std::string path = KeptFile("roundtrip_" + name + ".mcap");
  const Written w = WriteSample(path, options);
  EXPECT_FALSE(fs::exists(path + ".part"));

  auto reader = McapReader::Open(path);
  ASSERT_TRUE(reader) << reader.error().ToString();
  const McapSummary& s = (*reader)->summary();
  EXPECT_EQ(s.library, "floornav");
  ASSERT_EQ(s.schemas.size(), 1u);
  EXPECT_EQ(s.schemas.at(1).name, "floornav.Test");
  ASSERT_EQ(s.channels.size(), 2u);
  EXPECT_EQ(s.channels.at(1).topic, "/a");
  EXPECT_EQ(s.channels.at(1).metadata.at("k"), "v");
  ASSERT_TRUE(s.statistics);
  EXPECT_EQ(s.statistics->message_count, w.messages);
  EXPECT_EQ(s.statistics->channel_message_counts, w.per_channel);
  EXPECT_GT(s.chunk_indexes.size(), 3u);
  for (const auto& c : s.chunk_indexes) EXPECT_EQ(c.compression, GetParam());
  EXPECT_EQ(s.summary_offsets.size(), 4u);  // schemas, channels, statistics, chunk indexes

  ASSERT_TRUE((*reader)->Verify()) << (*reader)->Verify().error().ToString();
  std::uint64_t count = 0, last_time = 0;
  ASSERT_TRUE((*reader)->ForEachMessage([&](const McapMessage& m) {
    EXPECT_GE(m.log_time_ns, last_time);
    last_time = m.log_time_ns;
    EXPECT_NE(m.data.find(fmt::format(R"("i":{},)", count)), std::string_view::npos);
    ++count;
    return true;
  }));
  EXPECT_EQ(count, w.messages);
}

INSTANTIATE_TEST_SUITE_P(Compression, McapRoundTrip, ::testing::Values("zstd", "lz4", ""));

TEST(McapWriter, AnEmptyRecordingIsStillValid) {
  const std::string path = KeptFile("empty.mcap");
  {
    auto writer = McapWriter::Open(path);
    ASSERT_TRUE(writer);
  }  // the destructor finishes it
  auto reader = McapReader::Open(path);
  ASSERT_TRUE(reader) << reader.error().ToString();
  EXPECT_TRUE((*reader)->Verify());
  EXPECT_EQ((*reader)->summary().statistics->message_count, 0u);
}

TEST(McapWriter, RejectsUnknownChannelsAndBadOptions) {
  testing::TempDir dir;
  auto writer = McapWriter::Open(dir.File("x.mcap"));
  ASSERT_TRUE(writer);
  EXPECT_FALSE((*writer)->Write(7, 0, "{}"));
  EXPECT_FALSE((*writer)->AddChannel(3, "/x", "json"));
  McapWriterOptions bad;
  bad.compression = "gzip";
  EXPECT_FALSE(McapWriter::Open(dir.File("y.mcap"), bad));
}

TEST(McapWriter, OnlyTheFinishedFileHasTheRealName) {
  testing::TempDir dir;
  const std::string path = dir.File("run.mcap");
  auto writer = McapWriter::Open(path);
  ASSERT_TRUE(writer);
  EXPECT_TRUE(fs::exists(path + ".part"));
  EXPECT_FALSE(fs::exists(path));
  ASSERT_TRUE((*writer)->Finish());
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".part"));
}

// A damaged file: every prefix, and random byte flips, give an error or (for flips in payload
// bytes the CRCs do not cover) a clean read, never a crash.
class McapDamage : public ::testing::Test {
 protected:
  void SetUp() override {
    McapWriterOptions options;
    options.chunk_bytes = 4096;
    WriteSample(dir_.File("good.mcap"), options);
    bytes_ = *ReadFile(dir_.File("good.mcap"));
  }
  Expected<void> ReadAll(const std::string& content) {
    const std::string path = dir_.File("bad.mcap");
    std::ofstream(path, std::ios::binary | std::ios::trunc) << content;
    auto reader = McapReader::Open(path);
    if (!reader) return tl::unexpected(reader.error());
    if (auto ok = (*reader)->Verify(); !ok) return ok;
    return (*reader)->ForEachMessage([](const McapMessage&) { return true; });
  }
  testing::TempDir dir_;
  std::string bytes_;
};

TEST_F(McapDamage, TruncatedFilesAreErrors) {
  for (std::size_t n = 0; n < bytes_.size(); n += 1 + n / 7) {
    EXPECT_FALSE(ReadAll(bytes_.substr(0, n))) << n;
  }
}

TEST_F(McapDamage, FlippedBytesAreCaughtByTheCrcs) {
  std::mt19937 rng(7);
  int caught = 0;
  for (int i = 0; i < 300; ++i) {
    std::string damaged = bytes_;
    const std::size_t at = std::uniform_int_distribution<std::size_t>(0, bytes_.size() - 1)(rng);
    damaged[at] = static_cast<char>(damaged[at] ^ (1 + rng() % 255));
    caught += !ReadAll(damaged);
  }
  // zstd frames and both section CRCs cover every byte: a flip is always noticed.
  EXPECT_EQ(caught, 300);
}

TEST_F(McapDamage, HugeLengthsAreRefusedWithoutAllocating) {
  // The header record's length set to 2^63: refused by bounds, not by a failed allocation.
  std::string damaged = bytes_;
  for (int i = 0; i < 8; ++i) damaged[9 + i] = static_cast<char>(i == 7 ? 0x7F : 0xFF);
  auto result = ReadAll(damaged);
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, ErrorCode::kParse);
  // A chunk announcing 1 TiB uncompressed.
  McapReaderLimits limits;
  limits.max_chunk_bytes = 1024;
  std::ofstream(dir_.File("small.mcap"), std::ios::binary) << bytes_;
  auto reader = McapReader::Open(dir_.File("small.mcap"), limits);
  ASSERT_TRUE(reader);
  auto verify = (*reader)->Verify();
  ASSERT_FALSE(verify);
  EXPECT_NE(verify.error().message.find("exceeds the limit"), std::string::npos);
}

// A chunk's frame header is read before its announced size is allocated: bytes that are no
// frame, or a frame stating another size, are kParse even when the announced size could never
// be allocated.
TEST(McapDecompress, RefusesFromTheFrameHeaderBeforeAllocating) {
  const std::uint64_t huge = 1ull << 40;
  for (const std::string compression : {"zstd", "lz4"}) {
    SCOPED_TRACE(compression);
    auto garbage = mcap::Decompress(compression, "not a compressed frame", huge);
    ASSERT_FALSE(garbage);
    EXPECT_EQ(garbage.error().code, ErrorCode::kParse);
    const std::string data(5000, 'x');
    auto frame = mcap::Compress(compression, data, 1);
    ASSERT_TRUE(frame);
    auto lying = mcap::Decompress(compression, *frame, huge);
    ASSERT_FALSE(lying);
    EXPECT_EQ(lying.error().code, ErrorCode::kParse);
    auto right = mcap::Decompress(compression, *frame, data.size());
    ASSERT_TRUE(right) << right.error().ToString();
    EXPECT_EQ(*right, data);
    EXPECT_FALSE(mcap::Decompress(compression, *frame, data.size() - 1));
    auto nothing = mcap::Decompress(compression, "", 0);  // as before: no bytes, no records
    ASSERT_TRUE(nothing);
    EXPECT_TRUE(nothing->empty());
  }
}

// The in-memory reader (FromBytes) sees what the file reader sees: the same summary, messages
// and verdicts, on the whole file, on a damaged copy and on an unfinished prefix.
TEST_F(McapDamage, BytesInMemoryReadLikeTheFile) {
  const std::string path = dir_.File("good.mcap");
  auto file = McapReader::Open(path);
  auto memory = McapReader::FromBytes(bytes_, "good.mcap");
  ASSERT_TRUE(file && memory) << memory.error().ToString();
  EXPECT_EQ((*memory)->file_size(), (*file)->file_size());
  EXPECT_EQ((*memory)->summary().channels.size(), (*file)->summary().channels.size());
  EXPECT_EQ((*memory)->summary().chunk_indexes.size(), (*file)->summary().chunk_indexes.size());
  EXPECT_TRUE((*memory)->Verify());
  std::vector<std::string> from_file, from_memory;
  ASSERT_TRUE((*file)->ForEachMessage([&](const McapMessage& m) {
    from_file.emplace_back(m.data);
    return true;
  }));
  ASSERT_TRUE((*memory)->ForEachMessage([&](const McapMessage& m) {
    from_memory.emplace_back(m.data);
    return true;
  }));
  EXPECT_EQ(from_memory, from_file);

  std::string damaged = bytes_;
  damaged[bytes_.size() / 2] = static_cast<char>(damaged[bytes_.size() / 2] ^ 0x5A);
  auto bad = McapReader::FromBytes(damaged, "bad.mcap");
  EXPECT_FALSE(bad && (*bad)->Verify());
  auto cut = McapReader::FromBytes(bytes_.substr(0, bytes_.size() - 1), "cut.mcap");
  ASSERT_FALSE(cut);
  EXPECT_EQ(cut.error().code, ErrorCode::kParse);
  EXPECT_NE(cut.error().message.find("cut.mcap"), std::string::npos);

  const std::string prefix = bytes_.substr(0, bytes_.size() / 2);
  std::ofstream(dir_.File("run.mcap.part"), std::ios::binary) << prefix;
  auto unfinished_file = McapReader::OpenUnfinished(dir_.File("run.mcap.part"));
  auto unfinished = McapReader::FromBytesUnfinished(prefix, "run.mcap.part");
  ASSERT_TRUE(unfinished_file && unfinished);
  EXPECT_EQ((*unfinished)->summary().channels.size(), 2u);
  std::uint64_t in_file = 0, in_memory = 0;
  EXPECT_TRUE((*unfinished_file)->ForEachMessage([&](const McapMessage&) { return ++in_file; }));
  EXPECT_TRUE((*unfinished)->ForEachMessage([&](const McapMessage&) { return ++in_memory; }));
  EXPECT_GT(in_memory, 0u);
  EXPECT_EQ(in_memory, in_file);
}

}  // namespace
}  // namespace floornav::foxglove
