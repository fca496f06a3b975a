#include "floornav/core/stop_signals.h"

#include <gtest/gtest.h>

#include <csignal>

namespace floornav {
namespace {

TEST(StopSignalsTest, SigintAndSigtermAreRecordedNotFatal) {
  for (int signal : {SIGINT, SIGTERM}) {
    StopSignals stop;
    EXPECT_FALSE(StopSignals::Requested());
    std::raise(signal);
    EXPECT_TRUE(StopSignals::Requested());
    EXPECT_EQ(StopSignals::Signal(), signal);
  }
  EXPECT_EQ(StopSignals::Name(SIGINT), "SIGINT");
  EXPECT_EQ(StopSignals::Name(SIGTERM), "SIGTERM");
  EXPECT_EQ(StopSignals::ExitCode(SIGINT), 130);
  EXPECT_EQ(StopSignals::ExitCode(SIGTERM), 143);
}

TEST(StopSignalsTest, ANewInstanceStartsCleared) {
  {
    StopSignals stop;
    std::raise(SIGINT);
  }
  StopSignals again;
  EXPECT_FALSE(StopSignals::Requested());
}

TEST(StopSignalsTest, TheDestructorRestoresThePreviousHandlers) {
  struct sigaction before {};
  sigaction(SIGTERM, nullptr, &before);
  { StopSignals stop; }
  struct sigaction after {};
  sigaction(SIGTERM, nullptr, &after);
  EXPECT_EQ(after.sa_handler, before.sa_handler);
}

TEST(StopSignalsDeathTest, ASecondSignalExitsAtOnce) {
  EXPECT_EXIT(
      {
        StopSignals stop;
        std::raise(SIGINT);
        std::raise(SIGTERM);
      },
      ::testing::ExitedWithCode(143), "");
}

TEST(StopSignalsTest, ARobotLoopSeesASecondSignalAsTheFirst) {
  StopSignals stop(StopSignals::SecondSignal::kSameAsFirst);
  std::raise(SIGINT);
  std::raise(SIGINT);
  EXPECT_TRUE(StopSignals::Requested());
}

}  // namespace
}  // namespace floornav
