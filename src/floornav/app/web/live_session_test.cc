// LiveSession on the simulated office: the real Navigator behind the web API's session.
#include "floornav/app/web/live_session.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include "floornav/core/testing/test_support.h"
#include "floornav/sim/world.h"

namespace floornav::app::web {
namespace {

std::unique_ptr<LiveSession> MakeOffice(bool with_reference) {
  sim::World world = sim::MakeOfficeWorld();
  std::optional<mapping::OccupancyGrid> reference;
  if (with_reference) reference = sim::RasterizeWorld(world, 0.05);
  auto session = LiveSession::CreateSimulated(std::move(world), sim::SimulatorOptions{},
                                              nav::NavigatorOptions{}, LiveSessionOptions{},
                                              std::move(reference));
  EXPECT_TRUE(session) << session.error().ToString();
  return session ? std::move(*session) : nullptr;
}

TEST(LiveSessionTest, PublishesSnapshotsImagesAndAMapAsItRuns) {
  auto session = MakeOffice(false);
  ASSERT_TRUE(session);
  const auto before = session->Snapshot();
  session->RunCycles(12);
  const auto after = session->Snapshot();
  EXPECT_GT(after.sequence, before.sequence);
  EXPECT_NEAR(after.time_s, 1.2, 1e-6);
  EXPECT_EQ(after.sonar.size(), 16u);
  EXPECT_FALSE(session->CameraImage().empty());
  const cv::Mat mask = session->FloorMask();
  ASSERT_FALSE(mask.empty());
  EXPECT_EQ(mask.type(), CV_8UC1);
  EXPECT_GT(cv::countNonZero(mask), 0);  // the camera sees floor
  auto map = session->Map(Layer::kMap);
  ASSERT_TRUE(map) << map.error().ToString();
  int free_cells = 0;
  for (auto c : map->grid.cells()) free_cells += c == mapping::CellState::kFree;
  EXPECT_GT(free_cells, 50);
}

TEST(LiveSessionTest, GoalMakesTheRobotDriveTowardsIt) {
  auto session = MakeOffice(false);
  ASSERT_TRUE(session);
  session->RunCycles(5);
  const Pose2 start = *session->Snapshot().true_pose;
  const Point2 goal =
      start.translation() + Point2{1.5 * std::cos(start.yaw_rad), 1.5 * std::sin(start.yaw_rad)};
  auto answer = session->SetGoal(goal);
  ASSERT_TRUE(answer) << answer.error().ToString();
  EXPECT_GE(answer->path.size(), 2u);
  const int cycles = std::getenv("FLOORNAV_SANITIZED") ? 40 : 60;
  session->RunCycles(cycles);
  const auto s = session->Snapshot();
  EXPECT_LT(Distance(s.true_pose->translation(), goal), Distance(start.translation(), goal) - 0.4)
      << "mode " << s.mode << ": " << s.status_text;
  EXPECT_GE(s.trajectory.size(), 2u);
}

TEST(LiveSessionTest, GoalInsideAWallGetsThePlannersAnswer) {
  auto session = MakeOffice(true);
  ASSERT_TRUE(session);
  session->RunCycles(2);
  const sim::World world = sim::MakeOfficeWorld();
  ASSERT_FALSE(world.walls.empty());
  const auto& wall = world.walls.front();
  const Point2 inside = 0.5 * (wall.points[0] + wall.points[1]);
  auto answer = session->SetGoal(inside);
  ASSERT_FALSE(answer);
  EXPECT_EQ(answer.error().code, ErrorCode::kGoalBlocked) << answer.error().ToString();
}

TEST(LiveSessionTest, CommandsChangeTheMode) {
  auto session = MakeOffice(false);
  ASSERT_TRUE(session);
  ASSERT_TRUE(session->Stop());
  EXPECT_EQ(session->Snapshot().mode, "paused");
  EXPECT_TRUE(session->Resume());
  EXPECT_FALSE(session->Resume());  // not paused any more
  ASSERT_TRUE(session->SetPose({1.0, 2.0, 0.5}));
  session->RunCycles(1);
  EXPECT_NEAR(session->Snapshot().T_map_base.x, 1.0, 1e-6);
  auto relocalize = session->Relocalize();
  ASSERT_FALSE(relocalize);  // no reference map
  EXPECT_EQ(relocalize.error().code, ErrorCode::kUnsupported);
}

TEST(LiveSessionTest, SavesTheMapBuiltSoFar) {
  auto session = MakeOffice(false);
  ASSERT_TRUE(session);
  session->RunCycles(6);
  floornav::testing::TempDir dir;
  ASSERT_TRUE(session->SaveMap(dir.File("built.yaml")));
  EXPECT_TRUE(std::filesystem::exists(dir.File("built.pgm")));
}

}  // namespace
}  // namespace floornav::app::web
