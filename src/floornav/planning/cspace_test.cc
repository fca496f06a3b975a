// The fast C-space (separable disk growth, vectorised smoothing) equals the straightforward
// OpenCV version (dilation, exact distance transform, per-cell smoothing) cell for cell.
#include "floornav/planning/internal/cspace.h"

#include <gtest/gtest.h>

#include <random>

#include "floornav/core/testing/test_support.h"
#include "floornav/mapping/map_io.h"

namespace floornav::planning::internal {
namespace {

using mapping::CellState;

mapping::OccupancyGrid RandomGrid(std::mt19937& rng, int w, int h) {
  mapping::GridGeometry geo;
  geo.width = w;
  geo.height = h;
  geo.resolution_m = 0.05;
  mapping::OccupancyGrid grid(geo, CellState::kFree);
  std::uniform_int_distribution<int> state(0, 99);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int s = state(rng);
      grid.set(x, y,
               s < 6    ? CellState::kOccupied
               : s < 10 ? CellState::kUnknown
                        : CellState::kFree);
    }
  }
  return grid;
}

cv::Mat Compute(const mapping::OccupancyGrid& grid, const CSpaceParams& p, cv::Rect rect,
                bool reference) {
  const int k = p.exact ? 1 : p.subcells;
  cv::Mat blocked = cv::Mat::zeros(grid.height() * k, grid.width() * k, CV_8UC1);
  if (reference) {
    ComputeCSpaceReference(grid, p, rect, blocked);
  } else {
    ComputeCSpace(grid, p, rect, blocked);
  }
  return blocked;
}

TEST(CSpaceTest, FastGrowthAndSmoothingEqualTheDistanceTransformReference) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    const auto grid = RandomGrid(rng, 20 + trial % 7, 17 + trial % 5);
    CSpaceParams p;
    p.subcells = 1 + trial % 3;
    p.grow_cells = std::vector<double>{0.0, 1.0, 2.5, 4.0, 4.5, 6.3}[trial % 6];
    p.smoothing_passes = trial % 4;
    p.unknown_blocked = trial % 2 == 0;
    p.exact = trial % 9 == 0;
    const int k = p.exact ? 1 : p.subcells;
    const cv::Rect full(0, 0, grid.width() * k, grid.height() * k);
    const cv::Mat ref = Compute(grid, p, full, true);
    const cv::Mat fast = Compute(grid, p, full, false);
    ASSERT_EQ(cv::countNonZero(ref != fast), 0) << "trial " << trial;
    // A sub-rectangle gives the cells of the full computation.
    const cv::Rect sub(3, 4, 9, 7);
    const cv::Mat part = Compute(grid, p, sub, false);
    ASSERT_EQ(cv::countNonZero(part(sub) != ref(sub)), 0) << "trial " << trial;
  }
}

TEST(CSpaceTest, WillowGarageMapAtTwoSubcellsEqualsTheReference) {
  FLOORNAV_REQUIRE_DATA("maps/willow_garage/willow-full-0.05.yaml");
  auto grid = mapping::LoadRosMap(
      floornav::testing::DataPath("maps/willow_garage/willow-full-0.05.yaml").string());
  ASSERT_TRUE(grid) << grid.error().ToString();
  CSpaceParams p;
  p.subcells = 2;
  p.grow_cells = 0.225 / 0.025;
  p.smoothing_passes = 2;
  const cv::Rect full(0, 0, grid->width() * 2, grid->height() * 2);
  const cv::Mat ref = Compute(*grid, p, full, true);
  const cv::Mat fast = Compute(*grid, p, full, false);
  EXPECT_EQ(cv::countNonZero(ref != fast), 0);
  EXPECT_GT(cv::countNonZero(fast), 0);
}

}  // namespace
}  // namespace floornav::planning::internal
