#include "floornav/mapping/frame_integrator.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "floornav/mapping/testing/synthetic_camera.h"

namespace floornav::mapping {
namespace {

using testing::MakePinholeFloorCamera;
using testing::MaskFromFloorPredicate;

class FrameIntegratorTest : public ::testing::Test {
 protected:
  camera::FloorCamera cam_ = MakePinholeFloorCamera();
  FrameIntegrator integrator_{cam_, FrameIntegratorOptions{}, 0.05};
};

TEST_F(FrameIntegratorTest, OpenFloorVotesFreeWithinRangeAndNothingElse) {
  const cv::Mat mask = MaskFromFloorPredicate(cam_, [](Point2) { return true; });
  VoteGrid grid;
  auto stats = integrator_.Integrate(mask, Pose2{}, grid);
  ASSERT_TRUE(stats) << stats.error().message;
  EXPECT_GT(stats->free_cells, 500);
  EXPECT_EQ(stats->occupied_cells, 0);
  for (const CellIndex t : grid.AllocatedTiles()) {
    for (int y = 0; y < grid.tile_size(); ++y) {
      for (int x = 0; x < grid.tile_size(); ++x) {
        const CellIndex c{t.x * grid.tile_size() + x, t.y * grid.tile_size() + y};
        if (grid.VoteAt(c) == 0) continue;
        const Point2 p = grid.CellCenter(c);
        EXPECT_LE(Norm(p), FrameIntegratorOptions{}.max_range_m + 0.05) << p;
        EXPECT_GT(p.x, 0.0) << p;
        EXPECT_EQ(grid.VoteAt(c), 1);  // once per frame per cell
      }
    }
  }
}

TEST_F(FrameIntegratorTest, OnlyTheFootOfAWallVotesOccupiedAndBeyondIsUntouched) {
  const double wall_x = 2.0;
  const cv::Mat mask = MaskFromFloorPredicate(cam_, [&](Point2 p) { return p.x < wall_x; });
  VoteGrid grid;
  auto stats = integrator_.Integrate(mask, Pose2{}, grid);
  ASSERT_TRUE(stats);
  EXPECT_GT(stats->occupied_cells, 10);
  int occupied = 0, free_near_wall = 0;
  for (const CellIndex t : grid.AllocatedTiles()) {
    for (int y = 0; y < grid.tile_size(); ++y) {
      for (int x = 0; x < grid.tile_size(); ++x) {
        const CellIndex c{t.x * grid.tile_size() + x, t.y * grid.tile_size() + y};
        const int vote = grid.VoteAt(c);
        if (vote == 0) continue;
        const Point2 p = grid.CellCenter(c);
        EXPECT_LT(p.x, wall_x + 0.05 + 1e-9) << "voted beyond the foot at " << p;
        if (vote < 0) {
          ++occupied;
          EXPECT_NEAR(p.x, wall_x, 0.05 + 1e-9) << p;
        } else if (p.x > wall_x - 0.3) {
          ++free_near_wall;
        }
      }
    }
  }
  EXPECT_GT(occupied, 20);
  EXPECT_GT(free_near_wall, 20);
}

// The occupied votes are reported with the vote each cell held before: a wall that appears
// where the floor was seen (a person stepping in) shows its earlier free votes.
TEST_F(FrameIntegratorTest, OccupiedVotesComeWithTheVoteBefore) {
  const cv::Mat open = MaskFromFloorPredicate(cam_, [](Point2) { return true; });
  const cv::Mat wall = MaskFromFloorPredicate(cam_, [](Point2 p) { return p.x < 2.0; });
  VoteGrid grid;
  std::vector<OccupiedVote> occupied = {{{0, 0}, 99}};
  ASSERT_TRUE(integrator_.Integrate(open, Pose2{}, grid, &occupied));
  EXPECT_TRUE(occupied.empty());  // replaced, and open floor votes no obstacle
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(integrator_.Integrate(open, Pose2{}, grid));
  auto stats = integrator_.Integrate(wall, Pose2{}, grid, &occupied);
  ASSERT_TRUE(stats);
  ASSERT_EQ(static_cast<int>(occupied.size()), stats->occupied_cells);
  int inside_view = 0;
  for (const OccupiedVote& v : occupied) {
    EXPECT_EQ(grid.VoteAt(v.cell), v.vote_before - VoteGridOptions{}.vote_occupied);
    // Away from the edges of the view (where the floor's last cells fall outside the hull).
    if (std::abs(grid.CellCenter(v.cell).y) > 1.0) continue;
    ++inside_view;
    EXPECT_EQ(v.vote_before, 4) << grid.CellCenter(v.cell);
  }
  EXPECT_GT(inside_view, 20);
}

TEST_F(FrameIntegratorTest, ShortNoiseRunsDoNotMakeAFoot) {
  cv::Mat mask = MaskFromFloorPredicate(cam_, [](Point2) { return true; });
  cv::RNG rng(7);
  for (int k = 0; k < 2000; ++k) {  // isolated speckles of 1-2 pixels
    const int u = rng.uniform(0, mask.cols), v = rng.uniform(0, mask.rows - 1);
    mask.at<std::uint8_t>(v, u) = 0;
  }
  VoteGrid grid;
  auto stats = integrator_.Integrate(mask, Pose2{}, grid);
  ASSERT_TRUE(stats);
  EXPECT_EQ(stats->occupied_cells, 0);
  EXPECT_EQ(stats->columns_with_foot, 0);
}

TEST_F(FrameIntegratorTest, ThePoseRotatesAndTranslatesTheVotes) {
  const cv::Mat mask = MaskFromFloorPredicate(cam_, [](Point2 p) { return p.x < 2.0; });
  VoteGrid grid;
  const Pose2 T_map_base{10.0, -3.0, kPi / 2};  // facing +y
  ASSERT_TRUE(integrator_.Integrate(mask, T_map_base, grid));
  // The wall's foot is 2 m ahead: at y = -1 in the map.
  int occupied = 0;
  for (int cx = 180; cx < 220; ++cx) {
    for (int cy = -40; cy < 0; ++cy) {
      if (grid.VoteAt({cx, cy}) < 0) {
        ++occupied;
        EXPECT_NEAR(grid.CellCenter({cx, cy}).y, -1.0, 0.05 + 1e-9);
      }
    }
  }
  EXPECT_GT(occupied, 10);
  EXPECT_EQ(grid.VoteAt(grid.CellAt({10.0, -2.0})), 1);  // 1 m ahead: free
  EXPECT_EQ(grid.VoteAt(grid.CellAt({11.0, -3.0})), 0);  // to the side: unseen
  EXPECT_EQ(grid.VoteAt(grid.CellAt({10.0, -0.5})), 0);  // behind the wall: unseen
}

TEST_F(FrameIntegratorTest, EveryMapCellInViewIsVotedWhateverTheYaw) {
  const cv::Mat mask = MaskFromFloorPredicate(cam_, [](Point2) { return true; });
  for (double yaw : {0.0, 0.3, 0.7854, 1.2, 2.5, -2.0}) {
    VoteGrid grid;
    const Pose2 T{0.37, -0.11, yaw};
    ASSERT_TRUE(integrator_.Integrate(mask, T, grid));
    // Sample cells well inside the view (1..2.8 m ahead, +-15 degrees): all voted.
    int holes = 0, total = 0;
    for (double r = 1.0; r < 2.8; r += 0.02) {
      for (double a = -0.25; a <= 0.25; a += 0.01) {
        const Point2 p = T * Point2{r * std::cos(a), r * std::sin(a)};
        ++total;
        holes += grid.VoteAt(grid.CellAt(p)) != 1;
      }
    }
    EXPECT_EQ(holes, 0) << "yaw " << yaw << " of " << total;
  }
}

TEST_F(FrameIntegratorTest, BadInputIsRefusedAndVotesNothing) {
  VoteGrid grid;
  cv::Mat small(100, 100, CV_8UC1, cv::Scalar(255));
  auto wrong_size = integrator_.Integrate(small, Pose2{}, grid);
  ASSERT_FALSE(wrong_size);
  EXPECT_THAT(wrong_size.error().message, ::testing::HasSubstr("768x512"));
  cv::Mat colour(512, 768, CV_8UC3, cv::Scalar(255, 255, 255));
  EXPECT_FALSE(integrator_.Integrate(colour, Pose2{}, grid));
  cv::Mat good(512, 768, CV_8UC1, cv::Scalar(255));
  EXPECT_FALSE(integrator_.Integrate(good, Pose2{std::nan(""), 0, 0}, grid));
  EXPECT_FALSE(integrator_.Integrate(good, Pose2{0, 0, INFINITY}, grid));
  EXPECT_FALSE(integrator_.Integrate(good, Pose2{1e12, 0, 0}, grid));
  VoteGridOptions coarse;
  coarse.resolution_m = 0.1;
  VoteGrid other(coarse);
  EXPECT_FALSE(integrator_.Integrate(good, Pose2{}, other));
  EXPECT_EQ(grid.TileCount(), 0u);
  FrameIntegratorOptions bad;
  bad.max_range_m = -1;
  EXPECT_FALSE(FrameIntegrator::Make(cam_, bad, 0.05));
  EXPECT_FALSE(FrameIntegrator::Make(cam_, {}, 0.0));
}

TEST_F(FrameIntegratorTest, RepeatedFramesOfAWallMakeAnObstacleMap) {
  const cv::Mat mask = MaskFromFloorPredicate(cam_, [](Point2 p) { return p.x < 2.5; });
  VoteGrid grid;
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(integrator_.Integrate(mask, Pose2{}, grid));
  EXPECT_EQ(grid.StateAt(Point2{1.0, 0.0}), CellState::kFree);
  EXPECT_EQ(grid.StateAt(Point2{2.5 + 0.01, 0.0}), CellState::kOccupied);
  EXPECT_EQ(grid.StateAt(Point2{3.0, 0.0}), CellState::kUnknown);
}

}  // namespace
}  // namespace floornav::mapping
