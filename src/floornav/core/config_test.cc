#include "floornav/core/config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "floornav/core/testing/test_support.h"

namespace floornav::config {
namespace {

using ::testing::HasSubstr;

struct InnerOptions {
  double range_m = 4.0;
  int votes = 3;
};
template <class V>
void VisitFields(InnerOptions& o, V& v) {
  v("range_m", o.range_m);
  v("votes", o.votes);
}
Expected<void> Validate(const InnerOptions& o) {
  if (o.range_m <= 0) return MakeError(ErrorCode::kConfig, "range_m must be positive");
  return {};
}

struct TestOptions {
  std::string name = "office";
  bool verbose = false;
  std::uint64_t seed = 1;
  Pose2 start{1, 2, 0.5};
  std::vector<double> weights{1.0, 2.0};
  std::optional<double> limit;
  InnerOptions inner;
  std::vector<InnerOptions> layers;
};
template <class V>
void VisitFields(TestOptions& o, V& v) {
  v("name", o.name);
  v("verbose", o.verbose);
  v("seed", o.seed);
  v("start", o.start);
  v("weights", o.weights);
  v("limit", o.limit);
  v("inner", o.inner);
  v("layers", o.layers);
}

Expected<TestOptions> FromText(const std::string& text) {
  auto node = ParseYaml(text, "test.yaml");
  if (!node) return tl::unexpected(node.error());
  return DecodeYaml<TestOptions>(*node, "test.yaml");
}

TEST(ConfigTest, AbsentKeysKeepTheirDefaults) {
  auto o = FromText("inner: {votes: 5}\n");
  ASSERT_TRUE(o) << o.error().message;
  EXPECT_EQ(o->name, "office");
  EXPECT_EQ(o->inner.votes, 5);
  EXPECT_DOUBLE_EQ(o->inner.range_m, 4.0);
  EXPECT_FALSE(o->limit.has_value());
}

TEST(ConfigTest, ReadsEveryFieldType) {
  auto o = FromText(
      "name: lab\nverbose: true\nseed: 42\nstart: [3, 4, 1.5]\nweights: [0.5]\nlimit: 2.5\n"
      "layers:\n  - {range_m: 1}\n  - {votes: 9}\n");
  ASSERT_TRUE(o) << o.error().message;
  EXPECT_EQ(o->name, "lab");
  EXPECT_TRUE(o->verbose);
  EXPECT_EQ(o->seed, 42u);
  EXPECT_EQ(o->start, (Pose2{3, 4, 1.5}));
  EXPECT_EQ(o->weights, std::vector<double>{0.5});
  EXPECT_EQ(o->limit, 2.5);
  ASSERT_EQ(o->layers.size(), 2u);
  EXPECT_EQ(o->layers[1].votes, 9);
}

TEST(ConfigTest, UnknownKeyIsRejectedWithItsPathAndLine) {
  auto o = FromText("name: lab\ninner:\n  range_m: 2\n  rnage_m: 3\n");
  ASSERT_FALSE(o);
  EXPECT_EQ(o.error().code, ErrorCode::kConfig);
  EXPECT_THAT(o.error().message, HasSubstr("test.yaml:4"));
  EXPECT_THAT(o.error().message, HasSubstr("unknown key 'inner.rnage_m'"));
  EXPECT_THAT(o.error().message, HasSubstr("range_m"));  // lists the valid keys
}

TEST(ConfigTest, WrongTypeNamesKeyLineAndExpectedType) {
  auto o = FromText("inner:\n  votes: many\n");
  ASSERT_FALSE(o);
  EXPECT_THAT(o.error().message, HasSubstr("test.yaml:2"));
  EXPECT_THAT(o.error().message, HasSubstr("inner.votes: expected an integer, got 'many'"));
  EXPECT_FALSE(FromText("inner: 3\n"));
  EXPECT_FALSE(FromText("weights: 3\n"));
  EXPECT_FALSE(FromText("start: [1, 2]\n"));
  EXPECT_FALSE(FromText("inner: {votes: 1.5}\n"));
}

TEST(ConfigTest, NanAndInfinityAreRejected) {
  for (const char* text : {"inner: {range_m: .nan}\n", "inner: {range_m: .inf}\n",
                           "weights: [1, .nan]\n", "limit: -.inf\n"}) {
    auto o = FromText(text);
    ASSERT_FALSE(o) << text;
    EXPECT_THAT(o.error().message, HasSubstr("finite")) << text;
  }
}

TEST(ConfigTest, ValidateRunsOnNestedStructs) {
  auto o = FromText("inner: {range_m: -1}\n");
  ASSERT_FALSE(o);
  EXPECT_THAT(o.error().message, HasSubstr("range_m must be positive"));
}

TEST(ConfigTest, MissingFileIsNotFound) {
  auto o = LoadConfig<TestOptions>(std::string("/nonexistent/floornav.yaml"));
  ASSERT_FALSE(o);
  EXPECT_EQ(o.error().code, ErrorCode::kNotFound);
  EXPECT_THAT(o.error().message, HasSubstr("/nonexistent/floornav.yaml"));
}

TEST(ConfigTest, SyntaxErrorNamesTheLine) {
  floornav::testing::TempDir dir;
  const auto path = dir.File("bad.yaml");
  std::ofstream(path) << "name: lab\ninner: {votes: [1, 2\n";
  auto o = LoadConfig<TestOptions>(path);
  ASSERT_FALSE(o);
  EXPECT_EQ(o.error().code, ErrorCode::kParse);
  EXPECT_THAT(o.error().message, HasSubstr("bad.yaml:"));
}

TEST(ConfigTest, SetOverridesTheFileAndCreatesSections) {
  floornav::testing::TempDir dir;
  const auto path = dir.File("c.yaml");
  std::ofstream(path) << "name: lab\ninner: {votes: 2}\n";
  auto o = LoadConfig<TestOptions>(path, {"inner.votes=7", "weights=[3, 4]", "name=hall"});
  ASSERT_TRUE(o) << o.error().message;
  EXPECT_EQ(o->inner.votes, 7);
  EXPECT_EQ(o->name, "hall");
  EXPECT_EQ(o->weights, (std::vector<double>{3, 4}));
  auto no_file = LoadConfig<TestOptions>(std::nullopt, {"inner.range_m=1.5"});
  ASSERT_TRUE(no_file);
  EXPECT_DOUBLE_EQ(no_file->inner.range_m, 1.5);
}

TEST(ConfigTest, SetRejectsUnknownKeysAndMalformedAssignments) {
  auto o = LoadConfig<TestOptions>(std::nullopt, {"inner.nope=1"});
  ASSERT_FALSE(o);
  EXPECT_THAT(o.error().message, HasSubstr("inner.nope"));
  auto bad = LoadConfig<TestOptions>(std::nullopt, {"no-equals-sign"});
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kUsage);
}

TEST(ConfigTest, DumpRoundTripsThroughTheLoader) {
  TestOptions original;
  original.name = "dumped";
  original.inner.votes = 11;
  original.limit = 0.25;
  original.layers.push_back({2.0, 4});
  auto back = FromText(DumpYaml(original));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->name, "dumped");
  EXPECT_EQ(back->inner.votes, 11);
  EXPECT_EQ(back->limit, 0.25);
  ASSERT_EQ(back->layers.size(), 1u);
  EXPECT_EQ(back->layers[0].votes, 4);
  EXPECT_EQ(back->start, original.start);
}

}  // namespace
}  // namespace floornav::config
