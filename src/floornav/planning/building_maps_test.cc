// Real building maps with a 0.45 m robot: the planner passes every gap at least 5 cm wider than
// the robot and its paths never come closer to a wall than half the robot width.
//
// "Gap at least w + 5 cm" is measured on the map itself: cell corners whose exact distance to
// every obstacle square is >= (w + 0.05) / 2 are the places a robot centre could use with 2.5 cm
// to spare on each side; two such corners connected through such corners (a route along which
// every door and corridor is >= w + 5 cm wide) must be connected by the planner. For gaps not
// aligned with the grid we allow one C-space cell more (its half diagonal, 1.8 cm); aligned
// doors of exactly w + 5 cm are covered by planner_test.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <opencv2/imgproc.hpp>
#include <random>

#include "floornav/core/testing/test_support.h"
#include "floornav/mapping/map_io.h"
#include "floornav/planning/planner.h"
#include "floornav/planning/testing_reference.h"

namespace floornav::planning {
namespace {

using mapping::CellState;

bool IsObstacle(CellState s) { return s != CellState::kFree; }

// Smallest distance from the path to an obstacle cell square (exact, independent of the planner).
double Clearance(const mapping::OccupancyGrid& grid, const Path& path, double reach_m) {
  const auto& geo = grid.geometry();
  const double r = geo.resolution_m;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < path.waypoints.size(); ++i) {
    const Point2 a = path.waypoints[i - 1], b = path.waypoints[i];
    const int x0 = std::max(0, static_cast<int>((std::min(a.x, b.x) - reach_m - geo.origin.x) / r));
    const int x1 = std::min(grid.width() - 1,
                            static_cast<int>((std::max(a.x, b.x) + reach_m - geo.origin.x) / r));
    const int y0 = std::max(0, static_cast<int>((std::min(a.y, b.y) - reach_m - geo.origin.y) / r));
    const int y1 = std::min(grid.height() - 1,
                            static_cast<int>((std::max(a.y, b.y) + reach_m - geo.origin.y) / r));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        if (!IsObstacle(grid.at(x, y))) continue;
        const double px = geo.origin.x + x * r, py = geo.origin.y + y * r;
        // Cheap reject: far from the segment's bounding box.
        if (px > std::max(a.x, b.x) + reach_m || px + r < std::min(a.x, b.x) - reach_m ||
            py > std::max(a.y, b.y) + reach_m || py + r < std::min(a.y, b.y) - reach_m) {
          continue;
        }
        best = std::min(best, testing::SegmentSquareDistance(a, b, px, py, r));
      }
    }
  }
  return best;
}

class BuildingMapsTest : public ::testing::TestWithParam<std::string> {};

TEST_P(BuildingMapsTest, PassesGapsFiveCentimetresWiderThanTheRobotWithoutTouchingWalls) {
  const std::string rel = "maps/" + GetParam();
  FLOORNAV_REQUIRE_DATA(rel);
  auto grid = mapping::LoadRosMap(floornav::testing::DataPath(rel).string());
  ASSERT_TRUE(grid) << grid.error().ToString();
  const double width = 0.45, half = width / 2;
  PlannerOptions options;
  options.robot_width_m = width;
  options.unknown = "obstacle";
  VisibilityPlanner planner(options);
  ASSERT_TRUE(planner.SetMap(*grid));
  const double cs = planner.CSpace().geometry.resolution_m;

  // Corner clearance: distance from each lattice point to the nearest obstacle-cell corner.
  const int w = grid->width(), h = grid->height();
  cv::Mat far(h + 1, w + 1, CV_8UC1, cv::Scalar(255));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!IsObstacle(grid->at(x, y))) continue;
      far.at<std::uint8_t>(y, x) = far.at<std::uint8_t>(y + 1, x) = 0;
      far.at<std::uint8_t>(y, x + 1) = far.at<std::uint8_t>(y + 1, x + 1) = 0;
    }
  }
  cv::Mat dist;
  cv::distanceTransform(far, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  const double need_m = (width + 0.05) / 2 + cs * std::sqrt(0.5) + 0.002;
  cv::Mat ok = dist >= static_cast<float>(need_m / grid->resolution_m());
  cv::Mat labels;
  const int n = cv::connectedComponents(ok, labels, 4, CV_32S);
  ASSERT_GT(n, 1) << "no place on the map fits the robot";
  std::vector<std::vector<cv::Point>> members(static_cast<std::size_t>(n));
  for (int y = 0; y <= h; ++y) {
    for (int x = 0; x <= w; ++x) {
      const int l = labels.at<int>(y, x);
      if (l > 0) members[static_cast<std::size_t>(l)].push_back({x, y});
    }
  }
  std::mt19937 rng(17);
  const int queries = std::getenv("FLOORNAV_SANITIZED") ? 6 : 25;
  int planned = 0;
  for (int q = 0; q < queries; ++q) {
    // Components weighted by size: pick a random corner, then a partner in its component.
    std::uniform_int_distribution<int> ux(0, w), uy(0, h);
    cv::Point a;
    int l = 0;
    for (int tries = 0; tries < 100000 && l == 0; ++tries) {
      a = {ux(rng), uy(rng)};
      l = labels.at<int>(a.y, a.x);
    }
    ASSERT_GT(l, 0);
    const auto& pool = members[static_cast<std::size_t>(l)];
    const cv::Point b = pool[std::uniform_int_distribution<std::size_t>(0, pool.size() - 1)(rng)];
    const Point2 pa =
        grid->geometry().origin + Point2{double(a.x), double(a.y)} * grid->resolution_m();
    const Point2 pb =
        grid->geometry().origin + Point2{double(b.x), double(b.y)} * grid->resolution_m();
    auto r = planner.Plan(pa, pb);
    ASSERT_TRUE(r) << GetParam() << ": " << pa << " -> " << pb << ": " << r.error().ToString();
    EXPECT_FALSE(r->start_escaped);
    EXPECT_TRUE(planner.IsPathFree(r->path));
    EXPECT_GE(Clearance(*grid, r->path, half + 0.1), half - 1e-6)
        << GetParam() << ": " << pa << " -> " << pb;
    ++planned;
  }
  EXPECT_EQ(planned, queries);
}

INSTANTIATE_TEST_SUITE_P(RealMaps, BuildingMapsTest,
                         ::testing::Values("willow_garage/willow-full-0.05.yaml",
                                           "derived_intel/intel.yaml", "derived_aces/aces.yaml",
                                           "nav2_depot/depot.yaml", "nav2_warehouse/warehouse.yaml",
                                           "nav2_turtlebot3_world/turtlebot3_world.yaml"),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param.substr(0, info.param.find('/'));
                         });

}  // namespace
}  // namespace floornav::planning
