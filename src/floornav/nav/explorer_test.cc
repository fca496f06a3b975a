#include "floornav/nav/explorer.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "floornav/nav/grid_tools.h"

namespace floornav::nav {
namespace {

using mapping::CellState;

Timestamp At(double s) { return Timestamp{FromSeconds(s)}; }

// A 4 m x 2 m free room at 0.05 m cells, unknown around it, every wall mapped but the right
// one: one frontier, along the right edge.
mapping::OccupancyGrid Room() {
  mapping::GridGeometry g{100, 60, 0.05, {-0.5, -0.5}};
  mapping::OccupancyGrid grid(g);
  for (int y = 10; y < 50; ++y)
    for (int x = 10; x < 90; ++x)
      grid.set(x, y, x == 10 || y == 10 || y == 49 ? CellState::kOccupied : CellState::kFree);
  return grid;
}

// The room a 0.5 m robot needs, with a 0.08 m margin where it stands.
constexpr ViewReach kRobot{0.33, 0.25};

// A camera looking ahead: floor from 0.6 to 3 m within +-0.5 rad.
ViewFootprint Wedge() {
  ViewFootprint fp;
  fp.ray_step_rad = 0.03;
  for (int k = -16; k <= 16; ++k) fp.rays.push_back({k * 0.03, 0.6, 3.0});
  fp.far_m = 3.0;
  return fp;
}

Explorer Started(const ExploreOptions& o = {}) {
  Explorer e(o);
  e.SetFootprint(Wedge());
  e.Start(false, At(0));
  return e;
}

TEST(ExplorerTest, TheBestViewFacesTheFrontierFromKnownFloor) {
  const Explorer e = Started();
  const mapping::OccupancyGrid grid = Room();
  const std::vector<ExploreView> views = e.RankViews(grid, kRobot, Pose2{1.0, 1.0, kPi}, 6);
  ASSERT_FALSE(views.empty());
  for (std::size_t i = 1; i < views.size(); ++i) EXPECT_GE(views[i - 1].score, views[i].score);
  const ExploreView& best = views.front();
  EXPECT_EQ(grid.StateAt(best.pose.translation()), CellState::kFree);
  EXPECT_LT(std::abs(AngleDifference(best.pose.yaw_rad, 0.0)), 0.5);  // towards the open side
  EXPECT_GT(best.gain_m2, 1.0);
  // Seen from there, behind it is nothing unknown (the room's mapped wall stops the rays).
  EXPECT_LT(e.ViewGain(grid, Pose2{1.0, 1.0, kPi}), 0.05);
}

TEST(ExplorerTest, AViewpointTheRobotCannotStandOnIsNotChosen) {
  const Explorer e = Started();
  const mapping::OccupancyGrid grid = Room();
  // A robot wider than the room stands nowhere but where it is, and sees nothing new there.
  EXPECT_TRUE(e.RankViews(grid, ViewReach{1.5, 1.5}, Pose2{1.0, 1.0, kPi}, 6).empty());
}

TEST(ExplorerTest, AnUnreachableViewIsNotChosenAgain) {
  Explorer e = Started();
  const mapping::OccupancyGrid grid = Room();
  const Pose2 robot{1.0, 1.0, 0.0};
  const ExploreView first = e.RankViews(grid, kRobot, robot, 1).at(0);
  e.ViewUnreachable(first.pose);
  const ExploreView second = e.RankViews(grid, kRobot, robot, 1).at(0);
  EXPECT_GE(Distance(first.pose.translation(), second.pose.translation()), 0.5);
}

TEST(ExplorerTest, AViewTheRobotGotStuckOnIsGivenUpAFewTimesThenTheExplorationFails) {
  ExploreOptions o;
  o.stuck_views = 2;
  Explorer e = Started(o);
  const auto views = e.RankViews(Room(), kRobot, Pose2{1.0, 1.0, 0.0}, 1);
  ASSERT_EQ(views.size(), 1u);
  e.SetCurrent(views[0]);
  EXPECT_TRUE(e.GiveUpStuckView());
  EXPECT_FALSE(e.current().has_value());
  // The view given up is not chosen again.
  const auto next = e.RankViews(Room(), kRobot, Pose2{1.0, 1.0, 0.0}, 1);
  ASSERT_EQ(next.size(), 1u);
  EXPECT_GE(Distance(next[0].pose.translation(), views[0].pose.translation()), o.tried_radius_m);
  EXPECT_TRUE(e.GiveUpStuckView());
  EXPECT_FALSE(e.GiveUpStuckView());  // used up: the navigator fails the exploration
  // A new exploration may give views up again; the paper strategy never does.
  e.Start(false, At(10));
  EXPECT_TRUE(e.GiveUpStuckView());
  e.Start(true, At(20));
  EXPECT_FALSE(e.GiveUpStuckView());
}

TEST(ExplorerTest, AFrontierNotMappedFromTwoViewsIsDroppedAndSaidSo) {
  ExploreOptions o;
  o.view_tries = 2;
  Explorer e = Started(o);
  const mapping::OccupancyGrid grid = Room();
  const ViewReach free = kRobot;
  // The camera maps nothing: every look fails, until no view is left worth driving to.
  int looks = 0;
  for (; looks < 200; ++looks) {
    const std::vector<ExploreView> views = e.RankViews(grid, free, Pose2{3.0, 1.0, 0.0}, 1);
    if (views.empty()) break;
    e.ViewLooked(grid, views.front().pose);
  }
  EXPECT_GE(looks, 2);
  EXPECT_LT(looks, 200);
  EXPECT_GT(e.DroppedCells(), 0);
  const ExploreEnd end = e.Remaining(grid, free, Pose2{3.0, 1.0, 0.0});
  EXPECT_EQ(end.frontiers, 1);
  EXPECT_EQ(end.frontiers, end.dropped + end.out_of_view + end.too_little);
  EXPECT_NE(end.Describe().find("reachable viewpoint"), std::string::npos);
  // A new exploration forgets what was dropped.
  e.Start(false, At(1));
  EXPECT_EQ(e.DroppedCells(), 0);
  EXPECT_FALSE(e.RankViews(grid, free, Pose2{3.0, 1.0, 0.0}, 1).empty());
}

TEST(ExplorerTest, AFrontierWithNoReachableViewpointInRangeIsOutOfView) {
  const Explorer e = Started();
  mapping::OccupancyGrid grid = Room();
  // A wall 0.5 m from the left one shuts the robot into a slot too narrow to stand in; the
  // open right edge lies 3.5 m away behind it.
  for (int y = 10; y < 50; ++y) grid.set(20, y, CellState::kOccupied);
  const Pose2 robot{0.25, 1.0, 0.0};
  EXPECT_TRUE(e.RankViews(grid, kRobot, robot, 6).empty());
  const ExploreEnd end = e.Remaining(grid, kRobot, robot);
  EXPECT_EQ(end.frontiers, 1);
  EXPECT_EQ(end.out_of_view, 1);
}

TEST(ExplorerTest, TheCameraFootprintCountsUnknownFloorUpToTheFirstObstacle) {
  // Unknown all round a free cell, a wall 1 m ahead: only the floor before it counts.
  mapping::GridGeometry g{200, 200, 0.05, {-5.0, -5.0}};
  mapping::OccupancyGrid grid(g);
  grid.set(grid.geometry().CellAt({0.0, 0.0}), CellState::kFree);
  const ViewFootprint fp = Wedge();
  const std::vector<std::uint8_t> none;
  const ViewCounter open(grid, fp, none, {});
  const double all = open.UnknownArea(Pose2{0.0, 0.0, 0.0});
  EXPECT_NEAR(all, 0.5 * (3.0 * 3.0 - 0.6 * 0.6) * 33 * 0.03, 0.1);
  for (int y = 0; y < 200; ++y)
    grid.set(grid.geometry().CellAt({1.0, -5.0 + 0.05 * y}).x, y, CellState::kOccupied);
  const ViewCounter walled(grid, fp, none, {});
  // Only the floor from 0.6 m to the wall: 0.5 (1.0^2 - 0.6^2) rad, a little more at the sides.
  EXPECT_LT(walled.UnknownArea(Pose2{0.0, 0.0, 0.0}), 0.45);
  const std::vector<double> round = walled.UnknownAreaAllRound({0.0, 0.0}, 4);
  EXPECT_LT(round[0], 0.45);         // facing the wall
  EXPECT_NEAR(round[2], all, 0.15);  // facing away
}

TEST(ExplorerTest, TheTimeLimitAndTheRecheckPeriodCountFromTheStart) {
  ExploreOptions o;
  o.max_time_s = 10.0;
  Explorer e(o);
  e.Start(false, At(5));
  EXPECT_FALSE(e.TimeUp(At(15)));
  EXPECT_TRUE(e.TimeUp(At(15.1)));
  e.NoteCheck(At(5));
  EXPECT_FALSE(e.CheckDue(At(5) + FromSeconds(o.target_check_period_s / 2)));
  EXPECT_TRUE(e.CheckDue(At(5) + FromSeconds(o.target_check_period_s)));
}

TEST(ExplorerTest, ThePaperGoalLiesAheadUnlessGiven) {
  ExploreOptions o;
  Explorer e(o);
  const Point2 ahead = e.PaperGoal(Pose2{1.0, 2.0, kPi / 2}, std::nullopt);
  EXPECT_NEAR(ahead.x, 1.0, 1e-9);
  EXPECT_NEAR(ahead.y, 2.0 + o.paper_goal_distance_m, 1e-9);
  const Point2 given = e.PaperGoal(Pose2{}, Point2{7.0, 8.0});
  EXPECT_EQ(given.x, 7.0);
}

TEST(ExplorerTest, ThePictureShowsTheFrontierAndTheViewThatLooksAtIt) {
  Explorer e = Started();
  const mapping::OccupancyGrid grid = Room();
  const std::vector<Frontier> frontiers = FindFrontiers(grid, ExploreOptions{}.min_frontier_cells);
  ASSERT_EQ(frontiers.size(), 1u);
  // Before a view is chosen: the frontier, open, and no view.
  ExplorePicture pic = e.Picture(grid, frontiers, {});
  ASSERT_EQ(pic.frontiers.size(), 1u);
  EXPECT_EQ(pic.frontiers_total, 1);
  EXPECT_EQ(pic.frontiers[0].fate, FrontierFate::kOpen);
  EXPECT_EQ(pic.frontiers[0].size_cells, frontiers[0].size_cells);
  EXPECT_NEAR(pic.frontiers[0].centroid.x, frontiers[0].centroid.x, 1e-9);
  EXPECT_FALSE(pic.view);
  EXPECT_EQ(pic.view_frontier, -1);
  EXPECT_TRUE(pic.view_outline.empty());
  // The chosen view looks at it; its outline is the wedge from there.
  const std::vector<ExploreView> views = e.RankViews(grid, kRobot, Pose2{1.0, 1.0, kPi}, 1);
  ASSERT_EQ(views.size(), 1u);
  e.SetCurrent(views[0]);
  pic = e.Picture(grid, frontiers, {});
  ASSERT_TRUE(pic.view);
  EXPECT_NEAR(pic.view->pose.x, views[0].pose.x, 1e-12);
  EXPECT_NEAR(pic.view->pose.yaw_rad, views[0].pose.yaw_rad, 1e-12);
  EXPECT_EQ(pic.view_frontier, 0);
  ASSERT_EQ(pic.view_outline.size(), 2 * ExplorePicture::kOutlineRays);  // 33 rays, sampled
  const Point2 far_middle = pic.view_outline[ExplorePicture::kOutlineRays / 2];
  EXPECT_NEAR(Distance(far_middle, views[0].pose.translation()), 3.0, 1e-9);
  EXPECT_NEAR(Distance(pic.view_outline.back(), views[0].pose.translation()), 0.6, 1e-9);
  // A view facing away from the frontier looks at none.
  e.SetCurrent(ExploreView{Pose2{1.0, 1.0, kPi}});
  EXPECT_EQ(e.Picture(grid, frontiers, {}).view_frontier, -1);
}

TEST(ExplorerTest, ThePictureSaysWhichFrontiersWereGivenUpAndWhy) {
  ExploreOptions o;
  o.view_tries = 2;
  Explorer e = Started(o);
  // The room with its right wall mapped but for a 0.4 m doorway: a short frontier.
  mapping::OccupancyGrid grid = Room();
  for (int y = 11; y < 49; ++y)
    if (y < 27 || y > 34) grid.set(89, y, CellState::kOccupied);
  const std::vector<Frontier> frontiers = FindFrontiers(grid, o.min_frontier_cells);
  ASSERT_EQ(frontiers.size(), 1u);
  const Pose2 robot{3.0, 1.0, 0.0};
  // The camera maps nothing: every look fails until the frontier is dropped.
  for (int looks = 0; looks < 200; ++looks) {
    const std::vector<ExploreView> views = e.RankViews(grid, kRobot, robot, 1);
    if (views.empty()) break;
    e.ViewLooked(grid, views.front().pose);
  }
  e.ViewUnreachable(Pose2{0.0, 0.0, 0.0});
  const ExplorePicture pic = e.Picture(grid, frontiers, {});
  ASSERT_EQ(pic.frontiers.size(), 1u);
  EXPECT_EQ(pic.frontiers[0].fate, FrontierFate::kDropped);
  EXPECT_FALSE(pic.unreachable.empty());
  const std::vector<FrontierFate> fates = e.FrontierFates(grid, kRobot, robot, frontiers);
  EXPECT_EQ(fates, std::vector<FrontierFate>{FrontierFate::kDropped});
  EXPECT_EQ(ExploreEnd::Count(fates, 2).dropped, 1);
  EXPECT_STREQ(ToString(FrontierFate::kDropped), "dropped");

  // Shut in a slot: the frontier is out of view, as the final picture says.
  const Explorer fresh = Started();
  mapping::OccupancyGrid slot = Room();
  for (int y = 10; y < 50; ++y) slot.set(20, y, CellState::kOccupied);
  const Pose2 in_slot{0.25, 1.0, 0.0};
  const std::vector<Frontier> slot_frontiers = FindFrontiers(slot, o.min_frontier_cells);
  const std::vector<FrontierFate> slot_fates =
      fresh.FrontierFates(slot, kRobot, in_slot, slot_frontiers);
  const ExplorePicture end = fresh.Picture(slot, slot_frontiers, slot_fates);
  ASSERT_EQ(end.frontiers.size(), 1u);
  EXPECT_EQ(end.frontiers[0].fate, FrontierFate::kOutOfView);
  EXPECT_FALSE(end.view);
}

TEST(ExplorerTest, ThePictureIsBoundedAndShowsTheLargestFrontiersFirst) {
  // 12 x 12 free 3 x 3 islands in unknown space (9 frontier cells each) and one long free strip.
  mapping::GridGeometry g{400, 400, 0.05, {0.0, 0.0}};
  mapping::OccupancyGrid grid(g);
  for (int i = 0; i < 12; ++i)
    for (int j = 0; j < 12; ++j)
      for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 3; ++x) grid.set(10 + 6 * i + x, 10 + 6 * j + y, CellState::kFree);
  for (int x = 0; x < 390; ++x) grid.set(5 + x, 300, CellState::kFree);
  Explorer e = Started();
  for (int k = 0; k < 100; ++k) e.ViewUnreachable(Pose2{0.01 * k, 0.0, 0.0});
  const std::vector<Frontier> frontiers = FindFrontiers(grid, 6);
  ASSERT_EQ(frontiers.size(), 145u);
  const ExplorePicture pic = e.Picture(grid, frontiers, {});
  EXPECT_EQ(pic.frontiers_total, 145);
  ASSERT_EQ(pic.frontiers.size(), ExplorePicture::kMaxFrontiers);
  EXPECT_EQ(pic.frontiers[0].size_cells, 390);  // the strip first
  std::size_t cells = 0;
  for (const PictureFrontier& f : pic.frontiers) {
    cells += f.cells.size();
    EXPECT_GE(f.cells.size(), std::min<std::size_t>(ExplorePicture::kMinCellsPerFrontier,
                                                    static_cast<std::size_t>(f.size_cells)));
  }
  EXPECT_LE(cells, ExplorePicture::kMaxCells);
  EXPECT_LT(pic.frontiers[0].cells.size(), 390u);
  ASSERT_EQ(pic.unreachable.size(), ExplorePicture::kMaxUnreachable);
  EXPECT_NEAR(pic.unreachable.back().x, 0.99, 1e-12);  // the latest kept
}

}  // namespace
}  // namespace floornav::nav
