#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::app {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using testing::RunFloornav;

TEST(CliTest, HelpListsCommandsAndExitsZero) {
  auto r = RunFloornav(FLOORNAV_EXE, "--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.out, HasSubstr("print-config"));
  EXPECT_THAT(r.out, HasSubstr("bench"));
}

// `floornav bench --filter` runs what matches in every benchmark binary and skips the binaries
// where nothing does; a filter that matches nothing anywhere is an error that says so. (The
// sanitizer build has no benchmarks.)
TEST(CliTest, BenchFilterRunsOnlyWhatMatchesAndSaysWhenNothingDoes) {
  const std::filesystem::path bench_dir =
      std::filesystem::path(FLOORNAV_EXE).parent_path().parent_path() / "bench";
  if (!std::filesystem::is_directory(bench_dir)) GTEST_SKIP() << "no benchmarks built";
  const std::string dir = " --bench-dir " + bench_dir.string();
  auto r =
      RunFloornav(FLOORNAV_EXE, "bench --repetitions 1 --filter '^floor_lookup_768x512'" + dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("floor_lookup_768x512"));
  EXPECT_THAT(r.out, ::testing::Not(HasSubstr("phase1_10_images")));
  // Repetitions give aggregates, some with counters Google Benchmark writes as NaN.
  r = RunFloornav(
      FLOORNAV_EXE,
      "bench --repetitions 2 --filter '^floor_odometry.opencv_orb_peer/fast_threshold:20'" + dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("floor_odometry.opencv_orb_peer/fast_threshold:20"));
  // A peer named before the benchmark's arguments is paired with it: listed on its own line
  // under its case with the ratio, never as a case of its own.
  r = RunFloornav(
      FLOORNAV_EXE,
      "bench --repetitions 1 --filter '^render_walls_10(\\.peer_grid_index)?/10$'" + dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::ContainsRegex("\nrender_walls_10/10 "));
  EXPECT_THAT(r.out,
              ::testing::ContainsRegex("\n  render_walls_10\\.peer_grid_index/10 .* [0-9.]+x"));
  EXPECT_THAT(r.out, ::testing::Not(HasSubstr("\nrender_walls_10.peer")));
  r = RunFloornav(FLOORNAV_EXE, "bench --filter no_such_benchmark" + dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("no benchmark matches --filter 'no_such_benchmark'"));
}

TEST(CliTest, NoCommandIsAUsageError) {
  auto r = RunFloornav(FLOORNAV_EXE, "");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("subcommand"));
}

TEST(CliTest, UnknownCommandAndUnknownFlagAreUsageErrors) {
  EXPECT_EQ(RunFloornav(FLOORNAV_EXE, "fly").exit_code, 2);
  auto r = RunFloornav(FLOORNAV_EXE, "print-config --no-such-flag");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--no-such-flag"));
}

TEST(CliTest, BadLogLevelIsAUsageError) {
  auto r = RunFloornav(FLOORNAV_EXE, "print-config --log-level loud");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("loud"));
}

TEST(CliTest, PrintConfigDumpsDefaultsAndHonoursSet) {
  auto r = RunFloornav(FLOORNAV_EXE, "print-config --set random_seed=77");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("random_seed: 77"));
}

TEST(CliTest, PrintConfigShowsOneRobotSectionAndRejectsItsDerivedKeys) {
  auto r = RunFloornav(FLOORNAV_EXE, "print-config --set robot.footprint.half_width_m=0.25");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("robot:\n  footprint:\n"));
  EXPECT_THAT(r.out, HasSubstr("half_width_m: 0.25\n"));
  EXPECT_THAT(r.out, Not(HasSubstr("robot_width_m")));
  auto derived = RunFloornav(FLOORNAV_EXE, "print-config --set nav.robot_width_m=0.6");
  EXPECT_EQ(derived.exit_code, 1);
  EXPECT_THAT(derived.err, HasSubstr("nav.robot_width_m comes from the robot model"));
}

TEST(CliTest, ConfigErrorsAreRuntimeFailuresWithOneLineMessages) {
  floornav::testing::TempDir dir;
  std::ofstream(dir.File("bad.yaml")) << "random_sed: 3\n";
  auto r = RunFloornav(FLOORNAV_EXE, "print-config --config " + dir.File("bad.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("bad.yaml:1"));
  EXPECT_THAT(r.err, HasSubstr("unknown key 'random_sed'"));
  auto missing = RunFloornav(FLOORNAV_EXE, "print-config --config " + dir.File("none.yaml"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, HasSubstr("no such file"));
}

}  // namespace
}  // namespace floornav::app
