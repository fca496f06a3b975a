// The splits reader: the repository's file, ranges, and the errors naming file and field.
#include "floornav/eval/splits.h"

#include <gtest/gtest.h>

namespace floornav::eval {
namespace {

constexpr const char* kMinimal = R"(
hospital_floor: {tune: [1-3, 7], validation: [4-6]}
maps: {tune: [a], validation: [b]}
logs:
  intel: {tune: first_half, validation: second_half}
moving_ai: {tune: [dao/arena], validation: [dao/arena2]}
seeds: {tune: [1, 99], validation: [1000, 1099]}
worlds: {tune: [office], validation: [b]}
)";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  text.replace(text.find(from), from.size(), to);
  return text;
}

TEST(SplitsTest, ReadsAndExpandsRanges) {
  auto s = ParseSplits(kMinimal, "x.yaml");
  ASSERT_TRUE(s) << s.error().ToString();
  EXPECT_EQ(s->hospital_floor.tune, (std::vector<int>{1, 2, 3, 7}));
  EXPECT_EQ(s->hospital_floor.Get("validation"), (std::vector<int>{4, 5, 6}));
  EXPECT_EQ(s->maps.validation, (std::vector<std::string>{"b"}));
  EXPECT_EQ(s->logs.at("intel").tune, (std::vector<std::string>{"first_half"}));
  EXPECT_EQ(s->Seeds("validation").first, 1000u);
  EXPECT_EQ(s->Seeds("validation").last, 1099u);
  EXPECT_EQ(s->worlds.tune, (std::vector<std::string>{"office"}));
}

TEST(SplitsTest, RejectsUnknownKeysNamingFileAndField) {
  auto s = ParseSplits(Replace(kMinimal, "maps: {tune", "maps: {extra: [c], tune"), "x.yaml");
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kConfig);
  EXPECT_NE(s.error().message.find("x.yaml"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("maps"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("extra"), std::string::npos) << s.error().message;
  EXPECT_FALSE(ParseSplits(std::string(kMinimal) + "photos: {}\n", "x.yaml"));
}

TEST(SplitsTest, RejectsBadRangesOverlapsAndMissingHalves) {
  auto backwards = ParseSplits(Replace(kMinimal, "[4-6]", "[6-4]"), "x.yaml");
  ASSERT_FALSE(backwards);
  EXPECT_NE(backwards.error().message.find("hospital_floor.validation"), std::string::npos)
      << backwards.error().message;
  EXPECT_FALSE(ParseSplits(Replace(kMinimal, "[4-6]", "[4-x]"), "x.yaml"));
  EXPECT_FALSE(ParseSplits(Replace(kMinimal, "[4-6]", "[3-6]"), "x.yaml"));  // 3 on both sides
  EXPECT_FALSE(ParseSplits(Replace(kMinimal, "[1000, 1099]", "[50, 1099]"), "x.yaml"));
  EXPECT_FALSE(ParseSplits(Replace(kMinimal, "validation: [dao/arena2]", "x: []"), "x.yaml"));
  EXPECT_FALSE(ParseSplits(Replace(kMinimal, "second_half", "middle"), "x.yaml"));
  EXPECT_FALSE(ParseSplits("maps: [", "x.yaml"));
}

TEST(SplitsTest, TheRepositorysSplitsFileIsValid) {
  auto s = LoadSplits(DefaultSplitsPath());
  ASSERT_TRUE(s) << s.error().ToString();
  EXPECT_EQ(s->hospital_floor.tune.size() + s->hospital_floor.validation.size(), 65u);
  EXPECT_GE(3 * s->maps.validation.size(), s->maps.tune.size() + s->maps.validation.size());
  EXPECT_EQ(s->tune_seeds.first, 1u);
  EXPECT_EQ(s->validation_seeds.first, 1000u);
  EXPECT_FALSE(s->worlds.validation.empty());
}

TEST(SplitsTest, MissingFileIsAnError) { EXPECT_FALSE(LoadSplits("/nonexistent/splits.yaml")); }

}  // namespace
}  // namespace floornav::eval
