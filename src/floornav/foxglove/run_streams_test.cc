#include "floornav/foxglove/run_streams.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <set>
#include <thread>

#include "floornav/foxglove/recording_source.h"
#include "floornav/sim/camera_model.h"
#include "floornav/sim/simulator.h"
#include "floornav/sim/world.h"

namespace floornav::foxglove {
namespace {

namespace fs = std::filesystem;

TEST(GoalQueue, TheNewestGoalWinsAndIsTakenOnce) {
  GoalQueue q;
  EXPECT_FALSE(q.Take());
  q.Push({1, 2, 0});
  q.Push({3, 4, 0});
  const auto goal = q.Take();
  ASSERT_TRUE(goal);
  EXPECT_EQ(goal->x, 3);
  EXPECT_EQ(goal->y, 4);
  EXPECT_FALSE(q.Take());
  EXPECT_EQ(q.received(), 2u);
  EXPECT_EQ(q.replaced(), 1u);
}

// Network threads push while the control loop takes: every goal taken is one that was pushed,
// none is taken twice, and the counts add up.
TEST(GoalQueue, PushesFromOtherThreadsReachTheLoopIntact) {
  GoalQueue q;
  constexpr int kThreads = 4, kGoals = 2000;
  std::atomic<int> running = kThreads;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kGoals; ++i) q.Push({static_cast<double>(t), static_cast<double>(i), 0});
      --running;
    });
  }
  std::set<std::pair<int, int>> taken;
  std::uint64_t takes = 0;
  auto take = [&] {
    if (auto g = q.Take()) {
      EXPECT_TRUE(taken.emplace(static_cast<int>(g->x), static_cast<int>(g->y)).second);
      EXPECT_GE(g->x, 0);
      EXPECT_LT(g->x, kThreads);
      ++takes;
    }
  };
  while (running > 0) take();
  for (auto& th : threads) th.join();
  take();
  EXPECT_EQ(q.received(), static_cast<std::uint64_t>(kThreads * kGoals));
  EXPECT_EQ(takes + q.replaced(), q.received());
}

// A short simulated run fed to RunStreams with an MCAP file (no server: no goals), read back as
// a recording. (The goals from a live client: foxglove_mission_node_test.)
TEST(RunStreams, RecordsACycleLoopAsARecording) {
  auto world = sim::LoadWorld("office");
  ASSERT_TRUE(world);
  sim::Simulator sim(std::move(*world), sim::SimulatorOptions{});
  nav::Navigator navigator(sim.TrueCamera(), nav::NavigatorOptions{}, sim.SonarLayout());
  navigator.SetPose(sim.TruePose());
  const auto& cam = sim.options().camera;
  auto camera = MakeCameraInfo(sim.TrueCamera(), sim::CameraMatrix(cam.intrinsics));
  ASSERT_TRUE(camera);
  robot::RecordingHeader header;
  header.world = "office";
  header.camera = sim.TrueCamera();
  for (const auto& t : sim.SonarLayout()) header.sonar_poses.push_back(t.T_base_sonar);

  fs::create_directories(FLOORNAV_MCAP_TEST_DIR);
  RunStreamsOptions options;
  options.mcap_path = (fs::path(FLOORNAV_MCAP_TEST_DIR) / "run_streams.mcap").string();
  auto streams = RunStreams::Open(options, *camera, header);
  ASSERT_TRUE(streams) << streams.error().ToString();
  EXPECT_EQ((*streams)->LivePort(), -1);
  EXPECT_FALSE((*streams)->TakeGoal());

  int frames = 0;
  for (int i = 0; i < 30; ++i) {
    EXPECT_FALSE((*streams)->TakeGoal());
    nav::SensorInputs in;
    in.now = sim.Now();
    in.odometry = *sim.ReadOdometry();
    if (auto sonar = sim.ReadSonar()) in.sonar = *sonar;
    if (i % 2 == 0) {
      in.frame = *sim.Capture();
      ++frames;
    }
    const auto command = navigator.Update(in);
    (void)sim.SetVelocity(command.linear_mps, command.angular_radps);
    (*streams)->OnCycle({navigator, in, command, sim.TruePose(), sim.CollisionCount()});
    sim.Step(FromSeconds(0.1));
  }
  ASSERT_TRUE((*streams)->Finish());
  const RunStreamsStats stats = (*streams)->Stats();
  EXPECT_EQ(stats.cycles, 30u);
  EXPECT_EQ(stats.frames_recorded, static_cast<std::uint64_t>(frames));
  EXPECT_EQ(stats.record_error, "");

  auto source = RecordingSource::Open(options.mcap_path);
  ASSERT_TRUE(source) << source.error().ToString();
  ASSERT_EQ((*source)->frames().size(), static_cast<std::size_t>(frames));
  EXPECT_TRUE((*source)->frames().back().command.has_value());
  EXPECT_TRUE((*source)->frames().back().true_pose.has_value());
  EXPECT_EQ((*source)->header().world, "office");
}

TEST(RunStreams, AnUnwritableRecordingIsAnErrorAtOpen) {
  RunStreamsOptions options;
  options.mcap_path = "/nonexistent-dir/run.mcap";
  auto streams = RunStreams::Open(options, CameraInfo{}, robot::RecordingHeader{});
  ASSERT_FALSE(streams);
  EXPECT_EQ(streams.error().code, ErrorCode::kIo);
  options.mcap_path.clear();
  options.time_scale = -1;
  EXPECT_FALSE(RunStreams::Open(options, CameraInfo{}, robot::RecordingHeader{}));
}

}  // namespace
}  // namespace floornav::foxglove
