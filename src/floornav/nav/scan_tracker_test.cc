#include "floornav/nav/scan_tracker.h"

#include <gtest/gtest.h>

#include <random>

namespace floornav::nav {
namespace {

// Marks the cells along a segment as obstacles (segments through cell centres, so that the
// obstacle cells lie on the wall itself: cell (i, j) is centred on ((i + 0.5) * 0.05, ...)).
void Wall(mapping::VoteGrid& grid, Point2 a, Point2 b) {
  const double len = Distance(a, b);
  for (double t = 0; t <= len; t += 0.01) {
    const mapping::CellIndex c = grid.CellAt(a + (t / len) * (b - a));
    grid.SetVote(c, grid.options().min_vote);
  }
}

// Points on the walls seen from pose `truth`, in base_link, with a little noise.
std::vector<Point2> See(const std::vector<std::pair<Point2, Point2>>& walls, const Pose2& truth,
                        double max_range, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<Point2> out;
  const Pose2 inv = Inverse(truth);
  for (const auto& [a, b] : walls) {
    const double len = Distance(a, b);
    for (double t = 0; t <= len; t += 0.04) {
      Point2 p = inv * (a + (t / len) * (b - a));
      if (p.x < 0.2 || Norm(p) > max_range) continue;
      out.push_back(p + Point2{noise(rng), noise(rng)});
    }
  }
  return out;
}

camera::FloorCamera NoCamera() { return camera::FloorCamera{}; }

// A weak prior, so that one match shows where the map alone puts the robot (the navigator's
// default prior trusts odometry more and converges over several frames).
TrackingOptions WeakPrior() {
  TrackingOptions o;
  o.prior_xy_m = 0.03;
  o.prior_yaw_rad = 0.02;
  return o;
}

TEST(ScanTrackerTest, CornerCorrectsPositionAndHeading) {
  mapping::VoteGrid grid;
  const std::vector<std::pair<Point2, Point2>> walls = {{{3.025, -2.0}, {3.025, 2.0}},
                                                        {{0.0, 1.525}, {3.025, 1.525}}};
  for (const auto& [a, b] : walls) Wall(grid, a, b);
  const Pose2 truth{0.5, 0.1, 0.2};
  const auto points = See(walls, truth, 3.5, 1);
  ASSERT_GT(points.size(), 40u);
  ScanTracker tracker(NoCamera(), WeakPrior());
  const Pose2 predicted{0.56, 0.06, 0.2 + DegToRad(2.5)};
  const TrackResult r = tracker.Match(points, predicted, grid, nullptr);
  ASSERT_TRUE(r.accepted) << r.reason;
  EXPECT_LT(Distance(r.T_map_base.translation(), truth.translation()), 0.02);
  EXPECT_LT(std::abs(AngleDifference(r.T_map_base.yaw_rad, truth.yaw_rad)), DegToRad(0.5));
}

TEST(ScanTrackerTest, AMeasuredMotionHoldsTheHeadingAgainstAWrongMap) {
  // The map's wall is rotated by 0.05 rad against the truth (a map built while the heading
  // drifted): with the default prior the match turns the robot toward the wall; when the floor
  // odometry measured the motion (prior_yaw_measured_rad), the heading stays near the
  // prediction.
  mapping::VoteGrid grid;
  Wall(grid, {2.5 - 2.0 * std::tan(0.05), -2.0}, {2.5 + 2.0 * std::tan(0.05), 2.0});
  const Pose2 truth{0.0, 0.0, 0.0};
  const auto points = See({{{2.5, -2.0}, {2.5, 2.0}}}, truth, 3.5, 5);
  ScanTracker tracker(NoCamera(), TrackingOptions{});
  const TrackResult loose = tracker.Match(points, truth, grid, nullptr);
  const TrackResult held = tracker.Match(points, truth, grid, nullptr, /*motion_measured=*/true);
  ASSERT_TRUE(loose.accepted) << loose.reason;
  ASSERT_TRUE(held.accepted) << held.reason;
  EXPECT_GT(std::abs(loose.T_map_base.yaw_rad), 0.03);
  EXPECT_LT(std::abs(held.T_map_base.yaw_rad), 0.01);
}

TEST(ScanTrackerTest, CorridorKeepsThePredictionAlongItsLength) {
  mapping::VoteGrid grid;
  const std::vector<std::pair<Point2, Point2>> walls = {{{-5.0, -0.975}, {10.0, -0.975}},
                                                        {{-5.0, 1.025}, {10.0, 1.025}}};
  for (const auto& [a, b] : walls) Wall(grid, a, b);
  const Pose2 truth{0.0, 0.2, 0.0};
  const auto points = See(walls, truth, 3.5, 2);
  ScanTracker tracker(NoCamera(), WeakPrior());
  const Pose2 predicted{0.08, 0.26, DegToRad(1.5)};
  const TrackResult r = tracker.Match(points, predicted, grid, nullptr);
  ASSERT_TRUE(r.accepted) << r.reason;
  EXPECT_NEAR(r.T_map_base.y, truth.y, 0.015);     // across: the walls
  EXPECT_NEAR(r.T_map_base.x, predicted.x, 0.02);  // along: the prior
  EXPECT_LT(std::abs(AngleDifference(r.T_map_base.yaw_rad, 0.0)), DegToRad(0.4));
}

TEST(ScanTrackerTest, UsesTheReferenceMapObstacles) {
  mapping::VoteGrid live;
  mapping::VoteGrid seed;
  const std::vector<std::pair<Point2, Point2>> walls = {{{3.025, -2.0}, {3.025, 2.0}},
                                                        {{0.0, 1.525}, {3.025, 1.525}}};
  for (const auto& [a, b] : walls) Wall(seed, a, b);
  const mapping::OccupancyGrid reference = seed.ToOccupancyGrid();
  const Pose2 truth{0.5, 0.1, -0.1};
  ScanTracker tracker(NoCamera(), WeakPrior());
  const Pose2 predicted{0.45, 0.14, -0.1 - DegToRad(2.0)};
  const auto points = See(walls, truth, 3.5, 3);
  EXPECT_FALSE(tracker.Match(points, predicted, live, nullptr).accepted);
  const TrackResult r = tracker.Match(points, predicted, live, &reference);
  ASSERT_TRUE(r.accepted) << r.reason;
  EXPECT_LT(Distance(r.T_map_base.translation(), truth.translation()), 0.02);
}

TEST(ScanTrackerTest, WhereTheReferenceKnowsTheFloorTheLiveMapsObstaclesAreNotMatched) {
  // The reference knows a corner and the floor in front of it; the live map holds the same
  // walls 0.12 m off (built from a pose that was off after a relocalization). Matching both
  // would hold the robot between them; the reference alone puts it where it is.
  const std::vector<std::pair<Point2, Point2>> walls = {{{3.025, -2.0}, {3.025, 2.0}},
                                                        {{0.0, 1.525}, {3.025, 1.525}}};
  mapping::VoteGrid seed;
  for (double x = -0.5; x < 3.0; x += 0.05)
    for (double y = -2.0; y < 1.5; y += 0.05)
      seed.SetVote(seed.CellAt({x, y}), seed.options().max_vote);
  for (const auto& [a, b] : walls) Wall(seed, a, b);
  const mapping::OccupancyGrid reference = seed.ToOccupancyGrid();
  mapping::VoteGrid live;
  const Point2 off{-0.12, -0.12};
  for (const auto& [a, b] : walls) Wall(live, a + off, b + off);
  const Pose2 truth{0.5, 0.1, 0.0};
  TrackingOptions o = WeakPrior();
  ScanTracker tracker(NoCamera(), o);
  const Pose2 predicted{0.45, 0.05, 0.0};  // halfway to where the live map would put it
  const auto points = See(walls, truth, 3.5, 4);
  const TrackResult r = tracker.Match(points, predicted, live, &reference);
  ASSERT_TRUE(r.accepted) << r.reason;
  EXPECT_LT(Distance(r.T_map_base.translation(), truth.translation()), 0.02);
}

TEST(ScanTrackerTest, RefusesPointsThatMatchNothing) {
  mapping::VoteGrid grid;
  Wall(grid, {3.0, -2.0}, {3.0, 2.0});
  // The robot sees a wall the map does not have (a new room): mostly outliers.
  const auto points = See({{{-2.0, -3.0}, {-2.0, 3.0}}}, Pose2{0, 0, kPi}, 3.5, 4);
  ScanTracker tracker(NoCamera(), WeakPrior());
  const TrackResult r = tracker.Match(points, Pose2{0, 0, kPi}, grid, nullptr);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.T_map_base, (Pose2{0, 0, kPi}));
}

TEST(ScanTrackerTest, TooFewPointsKeepThePrediction) {
  mapping::VoteGrid grid;
  Wall(grid, {3.0, -2.0}, {3.0, 2.0});
  ScanTracker tracker(NoCamera(), WeakPrior());
  const TrackResult r = tracker.Match({{3.0, 0.0}, {3.0, 0.1}}, Pose2{0.1, 0, 0}, grid, nullptr);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.T_map_base, (Pose2{0.1, 0, 0}));
}

// 0.3 rad off, most of the walls' points lie farther than the field from where the prediction
// puts them: the normal match stops halfway and is refused; the wide search finds the heading.
TEST(ScanTrackerTest, AHeadingErrorPastTheFieldIsFoundByTheWideSearch) {
  mapping::VoteGrid grid;
  const std::vector<std::pair<Point2, Point2>> walls = {{{3.025, -3.0}, {3.025, 3.0}},
                                                        {{-1.0, 2.525}, {3.025, 2.525}}};
  for (const auto& [a, b] : walls) Wall(grid, a, b);
  const Pose2 truth{0.5, 0.1, 0.0};
  const auto points = See(walls, truth, 3.5, 6);
  const Pose2 predicted{0.53, 0.07, 0.3};
  TrackingOptions narrow = WeakPrior();
  narrow.wide_search_scale = 1.0;
  const TrackResult lost = ScanTracker(NoCamera(), narrow).Match(points, predicted, grid, nullptr);
  EXPECT_FALSE(lost.accepted);
  EXPECT_STREQ(lost.reason, "too few inliers");
  const TrackResult found =
      ScanTracker(NoCamera(), WeakPrior()).Match(points, predicted, grid, nullptr);
  // More than max_step_yaw_rad: proposed, for the navigator to take once frames agree.
  EXPECT_STREQ(found.reason, "correction too large");
  EXPECT_LT(std::abs(AngleDifference(found.proposed.yaw_rad, truth.yaw_rad)), 0.01);
  EXPECT_LT(Distance(found.proposed.translation(), truth.translation()), 0.05);
  EXPECT_EQ(found.T_map_base, predicted);
}

TEST(ScanTrackerTest, ValidateNamesTheField) {
  TrackingOptions o;
  o.prior_xy_m = 0.0;
  auto ok = Validate(o);
  ASSERT_FALSE(ok);
  EXPECT_NE(ok.error().message.find("prior_xy_m"), std::string::npos);
}

// Inliers are points, not residuals: a point matched to an isolated obstacle (a post, a table
// leg) gives two residuals, and counting both let a frame the map barely explains pass.
TEST(ScanTrackerTest, AFrameTheMapExplainsInOnlyAFewPostPointsIsRefused) {
  mapping::VoteGrid grid;
  const std::vector<Point2> posts = {{1.025, 0.525}, {1.525, -0.475}, {2.025, 0.025}};
  for (Point2 p : posts) grid.SetVote(grid.CellAt(p), grid.options().min_vote);
  std::vector<Point2> points;
  for (Point2 p : posts)
    for (int k = 0; k < 4; ++k) points.push_back(p + Point2{0.005 * k, -0.005 * k});
  // The rest of the frame: a wall the map does not have (far from every mapped obstacle).
  for (int k = 0; k < 22; ++k) points.push_back({3.0, -1.1 + 0.1 * k});
  ScanTracker tracker(NoCamera(), TrackingOptions{});
  const TrackResult r = tracker.Match(points, Pose2{}, grid, nullptr);
  EXPECT_FALSE(r.accepted);
  EXPECT_LE(r.inliers, 12);
}

}  // namespace
}  // namespace floornav::nav
