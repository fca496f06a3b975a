#include "floornav/mapping/vote_grid.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "floornav/core/testing/test_support.h"
#include "floornav/mapping/vote_io.h"

namespace floornav::mapping {
namespace {

using ::testing::HasSubstr;

TEST(VoteGridTest, UnvotedCellsAreUnknownAndCostNothing) {
  VoteGrid grid;
  EXPECT_EQ(grid.StateAt(Point2{3.0, -2.0}), CellState::kUnknown);
  EXPECT_EQ(grid.TileCount(), 0u);
  EXPECT_TRUE(grid.AllocatedBounds().empty());
  EXPECT_EQ(grid.ToOccupancyGrid().width(), 0);
}

TEST(VoteGridTest, VotesClampAndClassifyByThresholds) {
  VoteGridOptions o;
  VoteGrid grid(o);
  const CellIndex c{3, 4};
  grid.VoteFree(c);
  EXPECT_EQ(grid.StateAt(c), CellState::kUnknown);  // one sighting is not enough
  for (int i = 0; i < 100; ++i) grid.VoteFree(c);
  EXPECT_EQ(grid.VoteAt(c), o.max_vote);
  EXPECT_EQ(grid.StateAt(c), CellState::kFree);
  for (int i = 0; i < 100; ++i) grid.VoteOccupied(c);
  EXPECT_EQ(grid.VoteAt(c), o.min_vote);
  EXPECT_EQ(grid.StateAt(c), CellState::kOccupied);
}

TEST(VoteGridTest, AFreeCellSurvivesABriefObstacleAndAnObstacleFades) {
  VoteGrid grid;
  const CellIndex c{0, 0};
  for (int i = 0; i < 20; ++i) grid.VoteFree(c);
  grid.VoteOccupied(c);  // a person walks through for one frame
  EXPECT_EQ(grid.StateAt(c), CellState::kFree);
  for (int i = 0; i < 20; ++i) grid.VoteOccupied(c);
  EXPECT_EQ(grid.StateAt(c), CellState::kOccupied);
  int frames = 0;
  while (grid.StateAt(c) != CellState::kFree && frames < 100) {
    grid.VoteFree(c);
    ++frames;
  }
  EXPECT_EQ(grid.StateAt(c), CellState::kFree);
  EXPECT_LE(frames, 20);  // bounded by the clamp, however long the box stood there
}

TEST(VoteGridTest, GrowsInEveryDirectionKeepingExistingVotes) {
  VoteGrid grid;
  grid.SetVote({0, 0}, 5);
  grid.SetVote({-1000, 7}, -5);
  grid.SetVote({900, -800}, 3);
  grid.SetVote({-3, 1200}, 4);
  EXPECT_EQ(grid.VoteAt({0, 0}), 5);
  EXPECT_EQ(grid.VoteAt({-1000, 7}), -5);
  EXPECT_EQ(grid.VoteAt({900, -800}), 3);
  EXPECT_EQ(grid.VoteAt({-3, 1200}), 4);
  EXPECT_EQ(grid.TileCount(), 4u);
  // Only the touched tiles hold cells.
  EXPECT_LT(grid.BytesAllocated(), 4u * 32 * 32 + 100000u);
}

TEST(VoteGridTest, PointsMapToCellsOnTheAnchorLattice) {
  VoteGridOptions o;
  o.resolution_m = 0.1;
  VoteGrid grid(o, {0.03, -0.02});
  const CellIndex c = grid.CellAt({-0.05, 0.09});
  EXPECT_EQ(c, (CellIndex{-1, 1}));
  const Point2 centre = grid.CellCenter(c);
  EXPECT_NEAR(centre.x, -0.02, 1e-12);
  EXPECT_NEAR(centre.y, 0.13, 1e-12);
  EXPECT_EQ(grid.CellAt(centre), c);
}

TEST(VoteGridTest, DenseSnapshotAgreesWithStateAtEverywhere) {
  VoteGrid grid;
  for (int i = -40; i < 40; ++i) {
    grid.SetVote({i, i / 2}, 8);
    grid.SetVote({i, -i}, -8);
  }
  const OccupancyGrid occ = grid.ToOccupancyGrid();
  ASSERT_GT(occ.width(), 0);
  for (int y = 0; y < occ.height(); ++y) {
    for (int x = 0; x < occ.width(); ++x) {
      const Point2 p = occ.geometry().CellCenter({x, y});
      ASSERT_EQ(occ.at(x, y), grid.StateAt(p)) << x << "," << y;
    }
  }
  const CellBounds known = grid.KnownBounds();
  EXPECT_EQ(known.min_x, -40);
  EXPECT_EQ(known.max_x, 40);
}

TEST(VoteGridTest, SeedingFromAMapReproducesIt) {
  OccupancyGrid map(GridGeometry{10, 6, 0.05, {1.01, -2.0}});
  map.set(2, 3, CellState::kOccupied);
  map.set(9, 5, CellState::kFree);
  auto grid = VoteGrid::FromOccupancyGrid(map, {});
  ASSERT_TRUE(grid);
  const OccupancyGrid back = grid->ToOccupancyGrid({0, 0, 10, 6});
  EXPECT_EQ(back.cells(), map.cells());
  EXPECT_NEAR(back.geometry().origin.x, 1.01, 1e-12);
  VoteGridOptions other;
  other.resolution_m = 0.1;
  EXPECT_FALSE(VoteGrid::FromOccupancyGrid(map, other));
}

TEST(VoteGridTest, InvalidOptionsAreNamed) {
  VoteGridOptions o;
  o.tile_size_cells = 30;
  EXPECT_THAT(Validate(o).error().message, HasSubstr("tile_size_cells"));
  o = {};
  o.free_threshold = 0;
  EXPECT_FALSE(Validate(o));
  o = {};
  o.resolution_m = std::nan("");
  EXPECT_FALSE(Validate(o));
  o = {};
  o.max_vote = 300;
  EXPECT_FALSE(Validate(o));
}

TEST(VoteIoTest, SaveThenLoadIsLossless) {
  testing::TempDir dir;
  VoteGridOptions o;
  o.resolution_m = 0.1;
  o.max_vote = 20;
  VoteGrid grid(o, {0.5, -0.25});
  for (int i = -200; i < 200; i += 3) grid.SetVote({i, (i * 7) % 97}, (i % 41) - 20);
  ASSERT_TRUE(SaveVotes(grid, dir.File("m.votes")));
  auto back = LoadVotes(dir.File("m.votes"));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->options().max_vote, 20);
  EXPECT_DOUBLE_EQ(back->resolution_m(), 0.1);
  EXPECT_EQ(back->anchor(), grid.anchor());
  EXPECT_EQ(back->AllocatedBounds(), grid.AllocatedBounds());
  EXPECT_EQ(back->VotesIn(grid.AllocatedBounds()), grid.VotesIn(grid.AllocatedBounds()));
}

TEST(VoteIoTest, CorruptTruncatedAndForeignFilesAreRefused) {
  testing::TempDir dir;
  VoteGrid grid;
  grid.SetVote({1, 1}, 3);
  const std::string bytes = EncodeVotes(grid);
  EXPECT_THAT(DecodeVotes("P5\n1 1\n255\n", "x").error().message, HasSubstr("magic"));
  EXPECT_FALSE(DecodeVotes(bytes.substr(0, bytes.size() / 2), "x"));
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  EXPECT_THAT(DecodeVotes(flipped, "x").error().message, HasSubstr("CRC"));
  auto missing = LoadVotes(dir.File("none.votes"));
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
}

TEST(VoteIoTest, AFailedSaveLeavesNoFile) {
  testing::TempDir dir;
  VoteGrid grid;
  grid.SetVote({1, 1}, 3);
  EXPECT_FALSE(SaveVotes(grid, dir.File("no/such/dir/m.votes")));
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

}  // namespace
}  // namespace floornav::mapping
