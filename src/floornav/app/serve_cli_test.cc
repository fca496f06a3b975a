// `floornav serve` from the command line: usage errors and a short, bounded run.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::app {
namespace {

using testing::RunFloornav;

TEST(ServeCliTest, BindingBeyondTheLoopbackWithoutATokenIsAUsageError) {
  auto r = RunFloornav(FLOORNAV_EXE, "serve --bind 0.0.0.0 --port 0 --duration 1");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--token"), std::string::npos) << r.err;
}

TEST(ServeCliTest, UnknownRobotIsAUsageError) {
  auto r = RunFloornav(FLOORNAV_EXE, "serve --robot roomba --port 0 --duration 1");
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

TEST(ServeCliTest, MissingPageFolderIsARuntimeError) {
  floornav::testing::TempDir dir;
  auto r = RunFloornav(FLOORNAV_EXE, "serve --port 0 --duration 1 --web-dir " + dir.File("none"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("page folder"), std::string::npos) << r.err;
}

TEST(ServeCliTest, PrintsTheAddressAndStopsAfterTheDuration) {
  floornav::testing::TempDir dir;
  std::ofstream(dir.File("index.html")) << "<html></html>";
  auto r = RunFloornav(FLOORNAV_EXE,
                       "--json serve --port 0 --duration 1 --web-dir " + dir.path().string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"url\":\"http://127.0.0.1:"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace floornav::app
