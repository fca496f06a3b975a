#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::app {
namespace {

using ::testing::HasSubstr;
using testing::RunFloornav;

TEST(CliTest, HelpListsCommandsAndExitsZero) {
  auto r = RunFloornav(FLOORNAV_EXE, "--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.out, HasSubstr("print-config"));
  EXPECT_THAT(r.out, HasSubstr("bench"));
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
