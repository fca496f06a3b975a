#include "floornav/eval/soak.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace floornav::eval {
namespace {

using ::testing::HasSubstr;

SoakOptions TwoShortMissions() {
  SoakOptions o;
  o.missions = 2;
  o.worlds = {"office"};
  o.goals_per_mission = 1;
  o.goal_timeout_s = 60.0;
  o.warmup_missions = 1;
  return o;
}

TEST(SoakTest, OptionsAreChecked) {
  SoakOptions o = TwoShortMissions();
  o.worlds.clear();
  EXPECT_THAT(Validate(o).error().message, HasSubstr("worlds"));
  o = TwoShortMissions();
  o.warmup_missions = 2;
  EXPECT_THAT(Validate(o).error().message, HasSubstr("warmup_missions"));
  o = TwoShortMissions();
  o.max_memory_growth = -1;
  EXPECT_THAT(Validate(o).error().message, HasSubstr("max_memory_growth"));
  o = TwoShortMissions();
  o.first_mission = 0;
  EXPECT_THAT(Validate(o).error().message, HasSubstr("first_mission"));
  EXPECT_FALSE(RunSoak(TwoShortMissions(), RunConfig{}, SoakHooks{}));  // no memory probe
}

// The probe reports 100 MiB after the warm-up mission, then `final_mb`.
SoakReport RunWithMemory(double final_mb, double max_growth) {
  SoakOptions o = TwoShortMissions();
  o.max_memory_growth = max_growth;
  int calls = 0;
  std::vector<int> numbers;
  SoakHooks hooks;
  hooks.resident_mb = [&] { return ++calls == 1 ? 100.0 : final_mb; };
  hooks.mission_done = [&](const SoakMission& m) { numbers.push_back(m.number); };
  auto r = RunSoak(o, RunConfig{}, hooks);
  EXPECT_TRUE(r) << r.error().ToString();
  EXPECT_EQ(numbers, (std::vector<int>{1, 2}));
  return *r;
}

SoakMission MissionIn(const std::string& world) {
  SoakMission m;
  m.world = world;
  return m;
}

TEST(SoakTest, TheBaselineWaitsForTheWarmUpAndEveryWorldOnce) {
  const std::vector<SoakMission> missions = {MissionIn("a"), MissionIn("b"), MissionIn("a"),
                                             MissionIn("a"), MissionIn("c"), MissionIn("b")};
  EXPECT_EQ(BaselineIndex(missions, 2), 4u);  // "c" first ran in the fifth mission
  EXPECT_EQ(BaselineIndex(missions, 6), 5u);  // the warm-up ends later
  EXPECT_EQ(BaselineIndex(missions, 0), 4u);
  const std::vector<SoakMission> one_world = {MissionIn("a"), MissionIn("a"), MissionIn("a")};
  EXPECT_EQ(BaselineIndex(one_world, 2), 1u);
  EXPECT_EQ(BaselineIndex(one_world, 0), 0u);
  EXPECT_EQ(BaselineIndex({}, 3), 0u);
}

TEST(SoakTest, TwoMissionsRunAndMemoryGrowthIsJudged) {
  const SoakReport grew = RunWithMemory(150.0, 0.10);
  ASSERT_EQ(grew.missions.size(), 2u);
  EXPECT_EQ(grew.errors, 0) << grew.missions[0].error << grew.missions[1].error;
  EXPECT_EQ(grew.goals, 2);
  EXPECT_NE(grew.missions[0].seed, grew.missions[1].seed);
  EXPECT_DOUBLE_EQ(grew.baseline_resident_mb, 100.0);
  EXPECT_EQ(grew.baseline_mission, 1);
  EXPECT_DOUBLE_EQ(grew.memory_growth, 0.5);
  EXPECT_FALSE(grew.passed);
  EXPECT_THAT(Summary(grew), HasSubstr("soak FAILED"));
  EXPECT_EQ(ToJson(grew)["runs"].size(), 2u);

  // A run from mission 2 repeats the soak's mission 2: a long soak splits over processes.
  SoakOptions second = TwoShortMissions();
  second.first_mission = 2;
  second.missions = 1;
  second.warmup_missions = 0;
  SoakHooks hooks;
  hooks.resident_mb = [] { return 100.0; };
  auto rerun = RunSoak(second, RunConfig{}, hooks);
  ASSERT_TRUE(rerun) << rerun.error().ToString();
  ASSERT_EQ(rerun->missions.size(), 1u);
  EXPECT_EQ(rerun->missions[0].number, 2);
  EXPECT_EQ(rerun->missions[0].world, grew.missions[1].world);
  EXPECT_EQ(rerun->missions[0].seed, grew.missions[1].seed);
  EXPECT_EQ(rerun->missions[0].reached, grew.missions[1].reached);
}

}  // namespace
}  // namespace floornav::eval
