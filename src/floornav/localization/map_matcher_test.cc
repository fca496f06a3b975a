#include "floornav/localization/map_matcher.h"

#include <gtest/gtest.h>

#include <cmath>

#include "floornav/localization/testing/localization_testing.h"
#include "floornav/localization/testing/window_trials.h"

namespace floornav::localization {
namespace {

using mapping::CellState;
using mapping::GridGeometry;
using mapping::OccupancyGrid;

// A grid of free cells with walls drawn as occupied rectangles [x0, x1) x [y0, y1) in metres.
struct Rect {
  double x0, y0, x1, y1;
};
OccupancyGrid MakeWorld(double width_m, double height_m, const std::vector<Rect>& walls,
                        double res = 0.05) {
  GridGeometry g{static_cast<int>(std::round(width_m / res)),
                 static_cast<int>(std::round(height_m / res)),
                 res,
                 {0, 0}};
  OccupancyGrid grid(g, CellState::kFree);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const Point2 c = g.CellCenter({x, y});
      for (const Rect& r : walls) {
        if (c.x >= r.x0 && c.x < r.x1 && c.y >= r.y0 && c.y < r.y1) {
          grid.set(x, y, CellState::kOccupied);
        }
      }
    }
  }
  return grid;
}

// A 4 x 3 m room with 0.2 m walls.
std::vector<Rect> RoomWalls(double ox, double oy, double w, double h) {
  return {{ox, oy, ox + w, oy + 0.2},
          {ox, oy + h - 0.2, ox + w, oy + h},
          {ox, oy, ox + 0.2, oy + h},
          {ox + w - 0.2, oy, ox + w, oy + h}};
}

int CountNear(const std::vector<Angle>& angles, double amplitude_deg, double tol_deg) {
  int n = 0;
  for (const Angle& a : angles) n += std::abs(a.amplitude_deg - amplitude_deg) < tol_deg;
  return n;
}

TEST(VectorizeTest, RoomGivesFourWallsWithFreeOnTheLeft) {
  const OccupancyGrid grid = MakeWorld(5, 4, RoomWalls(0.5, 0.5, 4, 3));
  const LocalizerOptions options = PaperProfile();
  const auto segments = Vectorize(grid, options);
  // Inner faces (4) and outer faces (4).
  ASSERT_EQ(segments.size(), 8u);
  for (const Segment& s : segments) {
    const Point2 mid = s.centroid();
    const Point2 dir = (s.end - s.start) / s.length_m();
    const Point2 left = mid + 0.1 * Point2{-dir.y, dir.x};
    EXPECT_EQ(grid.StateAt(left), CellState::kFree) << "segment at " << mid;
    const Point2 right = mid - 0.1 * Point2{-dir.y, dir.x};
    EXPECT_EQ(grid.StateAt(right), CellState::kOccupied) << "segment at " << mid;
  }
}

TEST(ExtractAnglesTest, InsideCornersAre90AndOutsideCorners270) {
  const OccupancyGrid grid = MakeWorld(5, 4, RoomWalls(0.5, 0.5, 4, 3));
  const LocalizerOptions options = PaperProfile();
  const auto angles = ExtractAngles(Vectorize(grid, options), options);
  EXPECT_EQ(CountNear(angles, 90, 2), 4);
  EXPECT_EQ(CountNear(angles, 270, 2), 4);
  for (const Angle& a : angles) {
    if (std::abs(a.amplitude_deg - 90) > 2) continue;
    // The bisector of an inside corner points into the room.
    const Point2 inside =
        a.vertex + 0.3 * Point2{std::cos(a.orientation_rad), std::sin(a.orientation_rad)};
    EXPECT_EQ(grid.StateAt(inside), CellState::kFree);
    EXPECT_GT(inside.x, 0.7);
    EXPECT_LT(inside.x, 4.3);
  }
}

TEST(ExtractAnglesTest, DoorGapInAStraightWallIs180) {
  // One straight wall with a 0.3 m gap.
  const OccupancyGrid grid = MakeWorld(6, 2, {{0.5, 1.0, 2.8, 1.2}, {3.1, 1.0, 5.5, 1.2}});
  LocalizerOptions options = PaperProfile();
  const auto angles = ExtractAngles(Vectorize(grid, options), options);
  EXPECT_GE(CountNear(angles, 180, 3), 2);  // top face and bottom face
}

TEST(ExtractAnglesTest, TipOfAThinWallIsNear360) {
  const OccupancyGrid grid = MakeWorld(6, 3, {{1.0, 1.4, 5.0, 1.55}});
  LocalizerOptions options = PaperProfile();
  options.min_segment_length_m = 0.3;
  const auto angles = ExtractAngles(Vectorize(grid, options), options);
  EXPECT_EQ(CountNear(angles, 360, 5), 2);
}

// An office-like floor: rooms of different sizes off a corridor.
OccupancyGrid OfficeWorld() {
  std::vector<Rect> walls = RoomWalls(0, 0, 20, 12);
  walls.push_back({0, 6, 8, 6.2});
  walls.push_back({9, 6, 20, 6.2});
  walls.push_back({5, 6, 5.2, 12});
  walls.push_back({12, 0, 12.2, 4});
  walls.push_back({12, 5, 12.2, 6});
  walls.push_back({15, 8, 16, 9});  // pillar
  walls.push_back({2, 2, 3.5, 2.5});
  return MakeWorld(20, 12, walls);
}

TEST(MapMatcherTest, FindsARotatedWindowOfTheGlobalMap) {
  const OccupancyGrid global = OfficeWorld();
  const MapMatcher matcher(global, PaperProfile());
  const Pose2 truth{11.0, 5.5, 0.7};
  const OccupancyGrid local = testing::CutWindow(global, truth, 9.0);
  const auto result = matcher.Match(local);
  ASSERT_TRUE(result) << result.error().ToString();
  ASSERT_EQ(result->status, LocalizationResult::kLocalized) << result->reason;
  EXPECT_NEAR(result->T_global_local.x, truth.x, 0.1);
  EXPECT_NEAR(result->T_global_local.y, truth.y, 0.1);
  EXPECT_NEAR(AngleDifference(result->T_global_local.yaw_rad, truth.yaw_rad), 0, DegToRad(2));
  EXPECT_GT(result->confidence, 0.12);
}

TEST(MapMatcherTest, LikelihoodProfileFindsARotatedWindowAtAnotherResolution) {
  const OccupancyGrid global = OfficeWorld();
  const MapMatcher matcher(global, LikelihoodProfile());
  EXPECT_EQ(matcher.options().profile, "likelihood");
  const Pose2 truth{11.0, 5.5, 0.7};
  const OccupancyGrid local = testing::CutWindowAt(global, truth, 9.0, 0.1);
  const auto result = matcher.Match(local);
  ASSERT_TRUE(result) << result.error().ToString();
  ASSERT_EQ(result->status, LocalizationResult::kLocalized) << result->reason;
  EXPECT_NEAR(result->T_global_local.x, truth.x, 0.1);
  EXPECT_NEAR(result->T_global_local.y, truth.y, 0.1);
  EXPECT_NEAR(AngleDifference(result->T_global_local.yaw_rad, truth.yaw_rad), 0, DegToRad(2));
  EXPECT_GT(result->score, 0.8);
}

TEST(MapMatcherTest, LikelihoodProfileCallsAFeaturelessCorridorAmbiguous) {
  // A long straight corridor: every shift along it explains the walls equally well.
  const OccupancyGrid global = MakeWorld(40, 3, {{0, 0, 40, 0.1}, {0, 2.9, 40, 3}});
  const MapMatcher matcher(global, LikelihoodProfile());
  const OccupancyGrid local = testing::CutWindow(global, {20.0, 1.5, 0.0}, 6.0);
  const auto result = matcher.Match(local);
  ASSERT_TRUE(result) << result.error().ToString();
  EXPECT_NE(result->status, LocalizationResult::kLocalized) << result->reason;
}

TEST(MapMatcherTest, LikelihoodProfileMatchNearStaysInTheWindow) {
  const OccupancyGrid global = OfficeWorld();
  const MapMatcher matcher(global, LikelihoodProfile());
  const Pose2 truth{6.0, 7.0, -0.3};
  const OccupancyGrid local = testing::CutWindow(global, truth, 8.0);
  const Pose2 prior{truth.x + 0.4, truth.y - 0.3, truth.yaw_rad + 0.05};
  const auto result = matcher.MatchNear(local, prior, 1.0, DegToRad(10));
  ASSERT_TRUE(result) << result.error().ToString();
  ASSERT_FALSE(result->candidates.empty()) << result->reason;
  EXPECT_NEAR(result->T_global_local.x, truth.x, 0.1);
  EXPECT_NEAR(result->T_global_local.y, truth.y, 0.1);
}

TEST(LocalizerOptionsTest, RejectsAnUnknownProfile) {
  LocalizerOptions o;
  o.profile = "fast";
  EXPECT_FALSE(Validate(o));
  EXPECT_TRUE(Validate(PaperProfile()));
}

TEST(MapMatcherTest, MatchNearOnlyLooksAroundThePrior) {
  const OccupancyGrid global = OfficeWorld();
  const MapMatcher matcher(global, PaperProfile());
  const Pose2 truth{6.0, 7.0, -0.3};
  const OccupancyGrid local = testing::CutWindow(global, truth, 8.0);
  const Pose2 prior{truth.x + 0.4, truth.y - 0.3, truth.yaw_rad + 0.05};
  const auto result = matcher.MatchNear(local, prior, 1.0, 0.2);
  ASSERT_TRUE(result) << result.error().ToString();
  ASSERT_NE(result->status, LocalizationResult::kNotLocalized) << result->reason;
  EXPECT_NEAR(result->T_global_local.x, truth.x, 0.1);
  EXPECT_NEAR(result->T_global_local.y, truth.y, 0.1);
  EXPECT_NEAR(AngleDifference(result->T_global_local.yaw_rad, truth.yaw_rad), 0, DegToRad(2));
}

TEST(MapMatcherTest, LongSymmetricCorridorIsNotAConfidentPose) {
  // A 40 m corridor with identical doors every 4 m: a 6 m window cannot tell which door.
  std::vector<Rect> walls = {{0, 0, 40, 0.2}, {0, 2.2, 40, 2.4}};
  for (double x = 2; x < 38; x += 4) {
    walls.push_back({x, 0, x + 0.2, 0.2});
  }
  OccupancyGrid global = MakeWorld(40, 2.4, walls);
  // Door gaps: erase 0.9 m of the top wall every 4 m.
  for (double x = 1; x < 39; x += 4) {
    for (int y = 0; y < global.height(); ++y)
      for (int cx = static_cast<int>(x / 0.05); cx < static_cast<int>((x + 0.9) / 0.05); ++cx)
        if (global.geometry().CellCenter({cx, y}).y > 2.0) global.set(cx, y, CellState::kFree);
  }
  const MapMatcher matcher(global, PaperProfile());
  const Pose2 truth{17.0, 1.2, 0.4};
  const OccupancyGrid local = testing::CutWindow(global, truth, 6.0);
  const auto result = matcher.Match(local);
  ASSERT_TRUE(result) << result.error().ToString();
  EXPECT_NE(result->status, LocalizationResult::kLocalized)
      << "pose " << result->T_global_local << " confidence " << result->confidence;
}

TEST(MapMatcherTest, EmptyLocalMapIsAnError) {
  const MapMatcher matcher(OfficeWorld(), PaperProfile());
  const auto result = matcher.Match(OccupancyGrid(GridGeometry{0, 0, 0.05, {}}));
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, ErrorCode::kInvalidArgument);
}

TEST(MapMatcherTest, LocalMapWithoutCornersIsNotLocalized) {
  const MapMatcher matcher(OfficeWorld(), PaperProfile());
  const auto all_free = MakeWorld(5, 5, {});
  const auto result = matcher.Match(all_free);
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, LocalizationResult::kNotLocalized);
  EXPECT_FALSE(result->reason.empty());
}

TEST(MapMatcherTest, GlobalMapWithoutCornersIsNotLocalized) {
  const MapMatcher matcher(MakeWorld(5, 5, {}), PaperProfile());
  const auto result = matcher.Match(testing::CutWindow(OfficeWorld(), {10, 6, 0}, 8));
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, LocalizationResult::kNotLocalized);
  EXPECT_NE(result->reason.find("global"), std::string::npos);
}

TEST(MapMatcherTest, VeryDifferentResolutionIsRefused) {
  const MapMatcher matcher(OfficeWorld(), PaperProfile());
  const auto coarse = MakeWorld(20, 12, RoomWalls(0, 0, 20, 12), 0.5);
  const auto result = matcher.Match(coarse);
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, ErrorCode::kUnsupported);
}

TEST(MapMatcherTest, LocalMapAtTwiceTheResolutionStillMatches) {
  const OccupancyGrid global = OfficeWorld();
  const MapMatcher matcher(global, PaperProfile());
  const Pose2 truth{11.0, 5.5, 0.7};
  // Cut at 0.1 m cells.
  GridGeometry g{90, 90, 0.1, {-4.5, -4.5}};
  OccupancyGrid local(g);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) local.set(x, y, global.StateAt(truth * g.CellCenter({x, y})));
  const auto result = matcher.Match(local);
  ASSERT_TRUE(result) << result.error().ToString();
  ASSERT_NE(result->status, LocalizationResult::kNotLocalized) << result->reason;
  EXPECT_NEAR(result->T_global_local.x, truth.x, 0.15);
  EXPECT_NEAR(result->T_global_local.y, truth.y, 0.15);
  EXPECT_NEAR(AngleDifference(result->T_global_local.yaw_rad, truth.yaw_rad), 0, DegToRad(3));
}

TEST(LocalizerOptionsTest, RejectsNonPositiveSigma) {
  LocalizerOptions o;
  o.sigma_xy_m = 0;
  EXPECT_FALSE(Validate(o));
  EXPECT_TRUE(Validate(LikelihoodProfile()));
}

// The navigator's global matcher: the correlative search with local walls and floor that land
// in unknown global space scored below zero still finds a window of the global map.
TEST(MapMatcherTest, CorrelativeSearchWithUnknownSpacePenaltiesFindsAWindow) {
  const OccupancyGrid global = OfficeWorld();
  LocalizerOptions o;
  o.correlative_below_angles = 1000;
  o.correlative_max_wall_length_m = 1000;
  o.correlative_unknown_score = -0.3;
  o.correlative_free_unknown_score = -0.1;
  ASSERT_TRUE(Validate(o));
  const MapMatcher matcher(global, o);
  const Pose2 truth{11.0, 5.5, 0.7};
  const OccupancyGrid local = testing::CutWindow(global, truth, 6.0);
  const auto result = matcher.Match(local);
  ASSERT_TRUE(result) << result.error().ToString();
  ASSERT_FALSE(result->candidates.empty()) << result->reason;
  const Pose2 best = result->candidates.front().T_global_local;
  EXPECT_NEAR(best.x, truth.x, 0.15);
  EXPECT_NEAR(best.y, truth.y, 0.15);
  EXPECT_NEAR(AngleDifference(best.yaw_rad, truth.yaw_rad), 0, DegToRad(3));
}

TEST(LocalizerOptionsTest, RejectsUnknownSpaceScoresOutsideTheGridRange) {
  LocalizerOptions o;
  o.correlative_free_unknown_score = -2.0;
  EXPECT_FALSE(Validate(o));
  o.correlative_free_unknown_score = 0.0;
  o.correlative_unknown_score = 1.5;
  EXPECT_FALSE(Validate(o));
}

}  // namespace
}  // namespace floornav::localization
