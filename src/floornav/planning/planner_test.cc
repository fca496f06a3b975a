#include "floornav/planning/planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <queue>
#include <random>

#include "floornav/planning/testing_reference.h"

namespace floornav::planning {
namespace {

using mapping::CellState;
using mapping::GridGeometry;
using mapping::OccupancyGrid;

OccupancyGrid Room(int w, int h, double res = 0.05, CellState fill = CellState::kFree) {
  GridGeometry g;
  g.width = w;
  g.height = h;
  g.resolution_m = res;
  g.origin = {-1.0, 2.0};
  OccupancyGrid grid(g, fill);
  return grid;
}

void Box(OccupancyGrid& grid, int x0, int y0, int x1, int y1, CellState s = CellState::kOccupied) {
  x1 = std::min(x1, grid.width() - 1);
  y1 = std::min(y1, grid.height() - 1);
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) grid.set(x, y, s);
  }
}

// Clearance of a path from every occupied cell square (exact segment-square distances).
double PathClearance(const OccupancyGrid& grid, const Path& path, bool unknown_is_obstacle) {
  double best = std::numeric_limits<double>::infinity();
  const double r = grid.resolution_m();
  const auto& o = grid.geometry().origin;
  for (std::size_t i = 1; i < path.waypoints.size(); ++i) {
    for (int y = 0; y < grid.height(); ++y) {
      for (int x = 0; x < grid.width(); ++x) {
        const CellState s = grid.at(x, y);
        if (s == CellState::kFree || (s == CellState::kUnknown && !unknown_is_obstacle)) continue;
        best =
            std::min(best, testing::SegmentSquareDistance(path.waypoints[i - 1], path.waypoints[i],
                                                          o.x + x * r, o.y + y * r, r));
      }
    }
  }
  return best;
}

PlannerOptions Exact() {
  PlannerOptions o;
  o.exact = true;
  return o;
}

TEST(PlannerTest, EmptyRoomGivesTheStraightSegment) {
  VisibilityPlanner planner;
  ASSERT_TRUE(planner.SetMap(Room(60, 40)));
  auto r = planner.Plan({-0.5, 2.5}, {1.5, 3.5});
  ASSERT_TRUE(r) << r.error().ToString();
  ASSERT_EQ(r->path.waypoints.size(), 2u);
  EXPECT_NEAR(r->path.length_m, std::hypot(2.0, 1.0), 1e-9);
}

TEST(PlannerTest, ExactModeWrapsTightlyAroundASquare) {
  OccupancyGrid grid = Room(20, 20, 1.0);
  Box(grid, 8, 8, 11, 11);
  VisibilityPlanner planner(Exact());
  ASSERT_TRUE(planner.SetMap(grid));
  const Point2 o = grid.geometry().origin;
  auto r = planner.Plan(o + Point2{5, 5}, o + Point2{15, 15});
  ASSERT_TRUE(r) << r.error().ToString();
  // Around the corner (8, 12) or (12, 8): two segments of length hypot(3, 7).
  EXPECT_NEAR(r->path.length_m, 2 * std::hypot(3.0, 7.0), 1e-9);
  EXPECT_EQ(r->path.waypoints.size(), 3u);
  EXPECT_TRUE(planner.IsPathFree(r->path));
}

TEST(PlannerTest, PathsAreCollisionFreeAgainstGrownObstaclesAndLengthIsTheirSum) {
  std::mt19937 rng(3);
  PlannerOptions options;
  options.robot_width_m = 0.3;
  for (int trial = 0; trial < 12; ++trial) {
    OccupancyGrid grid = Room(50, 40);
    std::uniform_int_distribution<int> ux(0, 45), uy(0, 35), us(1, 5);
    for (int i = 0; i < 12; ++i) {
      const int x = ux(rng), y = uy(rng);
      Box(grid, x, y, x + us(rng), y + us(rng));
    }
    VisibilityPlanner planner(options);
    ASSERT_TRUE(planner.SetMap(grid));
    std::uniform_real_distribution<double> px(-1.0, 1.5), py(2.0, 4.0);
    int planned = 0;
    for (int q = 0; q < 15; ++q) {
      auto r = planner.Plan({px(rng), py(rng)}, {px(rng), py(rng)});
      if (!r) {
        EXPECT_TRUE(r.error().code == ErrorCode::kNoPath ||
                    r.error().code == ErrorCode::kGoalBlocked ||
                    r.error().code == ErrorCode::kStartBlocked)
            << r.error().ToString();
        continue;
      }
      ++planned;
      EXPECT_NEAR(r->path.length_m, Length(r->path.waypoints), 1e-9);
      EXPECT_TRUE(planner.IsPathFree(r->path));
      EXPECT_GE(PathClearance(grid, r->path, false), options.robot_width_m / 2 - 1e-6)
          << "trial " << trial << " query " << q;
    }
    EXPECT_GT(planned, 0);
  }
}

// Brute-force optimum: Dijkstra on every pair of convex corners (no tangency pruning, no lazy
// links) with the reference visibility test.
double BruteForceShortest(const OccupancyGrid& grid, Point2 a, Point2 b) {
  auto blocked = [&](int x, int y) {
    return x < 0 || y < 0 || x >= grid.width() || y >= grid.height() ||
           grid.at(x, y) != CellState::kFree;
  };
  std::vector<Point2> pts{a, b};
  for (int y = 0; y <= grid.height(); ++y) {
    for (int x = 0; x <= grid.width(); ++x) {
      const int n = blocked(x - 1, y - 1) + blocked(x, y - 1) + blocked(x - 1, y) + blocked(x, y);
      if (n == 1) pts.push_back({double(x), double(y)});
    }
  }
  std::vector<double> dist(pts.size(), std::numeric_limits<double>::infinity());
  std::vector<bool> done(pts.size(), false);
  dist[0] = 0;
  for (;;) {
    int u = -1;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if (!done[i] && (u < 0 || dist[i] < dist[u])) u = static_cast<int>(i);
    }
    if (u < 0 || !std::isfinite(dist[u])) break;
    done[u] = true;
    if (u == 1) break;
    for (std::size_t v = 0; v < pts.size(); ++v) {
      if (done[v]) continue;
      const double d = dist[u] + Distance(pts[u], pts[v]);
      if (d < dist[v] && testing::ReferenceVisible(blocked, pts[u], pts[v])) dist[v] = d;
    }
  }
  return dist[1];
}

TEST(PlannerTest, ExactModeMatchesBruteForceVisibilityGraph) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 25; ++trial) {
    OccupancyGrid grid = Room(16, 14, 1.0);
    grid.mutable_cells().assign(grid.cells().size(), CellState::kFree);
    std::bernoulli_distribution b(0.28);
    for (auto& c : grid.mutable_cells()) c = b(rng) ? CellState::kOccupied : CellState::kFree;
    VisibilityPlanner planner(Exact());
    ASSERT_TRUE(planner.SetMap(grid));
    std::uniform_int_distribution<int> ux(0, 16), uy(0, 14);
    const Point2 o = grid.geometry().origin;
    for (int q = 0; q < 20; ++q) {
      const Point2 a{double(ux(rng)), double(uy(rng))}, c{double(ux(rng)), double(uy(rng))};
      if (a == c) continue;
      // A query point on a pinch corner (two diagonal cells blocked) belongs to one cell only
      // (the Moving AI convention, tested on the benchmark data); the brute force does not
      // model that.
      auto pinch = [&](Point2 p) {
        auto blocked = [&](int x, int y) {
          return x < 0 || y < 0 || x >= grid.width() || y >= grid.height() ||
                 grid.at(x, y) != CellState::kFree;
        };
        const int x = static_cast<int>(p.x), y = static_cast<int>(p.y);
        const bool ll = blocked(x - 1, y - 1), lr = blocked(x, y - 1), ul = blocked(x - 1, y),
                   ur = blocked(x, y);
        return (ll && ur && !lr && !ul) || (lr && ul && !ll && !ur);
      };
      if (pinch(a) || pinch(c)) continue;
      auto r = planner.Plan(o + a, o + c);
      const double expected = BruteForceShortest(grid, a, c);
      if (!r) {
        // Start or goal corners without a free cell, or disconnected.
        EXPECT_NE(r.error().code, ErrorCode::kInternal);
        if (r.error().code == ErrorCode::kNoPath) {
          EXPECT_FALSE(std::isfinite(expected));
        }
        continue;
      }
      ASSERT_TRUE(std::isfinite(expected)) << "trial " << trial << " " << a << " -> " << c;
      EXPECT_NEAR(r->path.length_m, expected, 1e-9) << "trial " << trial << " " << a << " -> " << c;
    }
  }
}

TEST(PlannerTest, StartEqualsGoalIsAValidZeroLengthPath) {
  VisibilityPlanner planner;
  ASSERT_TRUE(planner.SetMap(Room(40, 40)));
  auto r = planner.Plan({0.0, 3.0}, {0.0, 3.0});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->path.length_m, 0.0);
  EXPECT_EQ(r->path.waypoints.size(), 1u);
}

TEST(PlannerTest, NanIsInvalidArgumentAndOutsideIsOutOfMap) {
  VisibilityPlanner planner;
  ASSERT_TRUE(planner.SetMap(Room(40, 40)));
  auto nan = planner.Plan({std::nan(""), 3.0}, {0.0, 3.0});
  ASSERT_FALSE(nan);
  EXPECT_EQ(nan.error().code, ErrorCode::kInvalidArgument);
  auto out = planner.Plan({0.0, 3.0}, {50.0, 3.0});
  ASSERT_FALSE(out);
  EXPECT_EQ(out.error().code, ErrorCode::kOutOfMap);
  VisibilityPlanner empty;
  EXPECT_EQ(empty.Plan({0, 0}, {1, 1}).error().code, ErrorCode::kInvalidArgument);
}

TEST(PlannerTest, GoalInObstacleIsRejectedOrMovedToTheNearestReachablePoint) {
  OccupancyGrid grid = Room(60, 40);
  Box(grid, 30, 0, 39, 39);  // a thick wall from bottom to top
  VisibilityPlanner reject;
  ASSERT_TRUE(reject.SetMap(grid));
  const Point2 in_wall = grid.geometry().CellCenter({31, 20});
  auto r = reject.Plan(grid.geometry().CellCenter({5, 20}), in_wall);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kGoalBlocked);

  PlannerOptions o;
  o.goal_in_obstacle = "nearest";
  VisibilityPlanner nearest(o);
  ASSERT_TRUE(nearest.SetMap(grid));
  auto m = nearest.Plan(grid.geometry().CellCenter({5, 20}), in_wall);
  ASSERT_TRUE(m) << m.error().ToString();
  EXPECT_TRUE(m->goal_moved);
  // The nearest reachable point is left of the wall, grown by the half width.
  const double wall_x = grid.geometry().origin.x + 30 * 0.05;
  EXPECT_NEAR(m->goal_used.x, wall_x - 0.225, 0.03);
  EXPECT_TRUE(nearest.IsPathFree(m->path));
}

TEST(PlannerTest, SeparatedRegionsGiveNoPath) {
  OccupancyGrid grid = Room(60, 40);
  Box(grid, 30, 0, 31, 39);
  VisibilityPlanner planner;
  ASSERT_TRUE(planner.SetMap(grid));
  auto r = planner.Plan(grid.geometry().CellCenter({5, 20}), grid.geometry().CellCenter({55, 20}));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kNoPath);
}

TEST(PlannerTest, StartInsideTheGrownZoneEscapesToTheNearestFreePointAndReportsIt) {
  OccupancyGrid grid = Room(60, 40);
  Box(grid, 0, 0, 59, 4);  // floor wall
  VisibilityPlanner planner;
  ASSERT_TRUE(planner.SetMap(grid));
  const Point2 start = grid.geometry().CellCenter({20, 7});  // 0.125 m from the wall
  auto r = planner.Plan(start, grid.geometry().CellCenter({20, 30}));
  ASSERT_TRUE(r) << r.error().ToString();
  EXPECT_TRUE(r->start_escaped);
  const double wall_top = grid.geometry().origin.y + 5 * 0.05;
  // Within one C-space cell of the grown boundary (the C-space is made of whole cells).
  EXPECT_GE(r->start_used.y, wall_top + 0.225 - 1e-6);
  EXPECT_LE(r->start_used.y, wall_top + 0.225 + planner.CSpace().geometry.resolution_m + 1e-6);
  EXPECT_NEAR(r->start_used.x, start.x, 1e-6);
  EXPECT_EQ(r->path.waypoints.front(), r->start_used);
  EXPECT_TRUE(planner.IsPathFree(r->path));
}

TEST(PlannerTest, RobotWiderThanEveryCorridorFailsFastWithAClearError) {
  OccupancyGrid grid = Room(60, 40);
  for (int x = 0; x < 60; x += 8) Box(grid, x, 0, x, 39);  // corridors 0.35 m wide
  PlannerOptions o;
  o.robot_width_m = 0.6;
  VisibilityPlanner planner(o);
  ASSERT_TRUE(planner.SetMap(grid));
  auto r = planner.Plan(grid.geometry().CellCenter({4, 5}), grid.geometry().CellCenter({4, 35}));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kStartBlocked);
  EXPECT_NE(r.error().message.find("robot_width_m"), std::string::npos);
}

TEST(PlannerTest, DoorFiveCentimetresWiderThanTheRobotStaysOpen) {
  OccupancyGrid grid = Room(80, 60);
  Box(grid, 0, 30, 79, 31);                     // wall across the room
  Box(grid, 35, 30, 44, 31, CellState::kFree);  // 10 cells = 0.50 m door
  VisibilityPlanner planner;                    // the defaults
  ASSERT_TRUE(planner.SetMap(grid));
  auto r = planner.Plan(grid.geometry().CellCenter({10, 10}), grid.geometry().CellCenter({70, 50}));
  ASSERT_TRUE(r) << r.error().ToString();
  EXPECT_GE(PathClearance(grid, r->path, false), 0.225 - 1e-6);
  // A door narrower than the robot closes.
  Box(grid, 35, 30, 35, 31);
  Box(grid, 44, 30, 44, 31);  // now 0.40 m
  ASSERT_TRUE(planner.SetMap(grid));
  auto closed =
      planner.Plan(grid.geometry().CellCenter({10, 10}), grid.geometry().CellCenter({70, 50}));
  ASSERT_FALSE(closed);
  EXPECT_EQ(closed.error().code, ErrorCode::kNoPath);
}

TEST(PlannerTest, UnknownCellsAreFreeOrObstaclesByOption) {
  OccupancyGrid grid = Room(60, 40);
  Box(grid, 20, 0, 40, 39, CellState::kUnknown);
  VisibilityPlanner explore;
  ASSERT_TRUE(explore.SetMap(grid));
  const Point2 a = grid.geometry().CellCenter({5, 20}), b = grid.geometry().CellCenter({55, 20});
  auto r = explore.Plan(a, b);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->path.waypoints.size(), 2u);
  PlannerOptions o;
  o.unknown = "obstacle";
  VisibilityPlanner careful(o);
  ASSERT_TRUE(careful.SetMap(grid));
  EXPECT_EQ(careful.Plan(a, b).error().code, ErrorCode::kNoPath);
}

// A 3 m x 3 m room with a block in the middle. Over the block is unknown space (2 m of the
// way), under it known floor. The route over is the shorter one; with unknown_cost 3 the robot
// goes under, over known floor only; with 1.2 the route over still saves enough.
TEST(PlannerTest, UnknownCostPrefersKnownFloorUnlessTheGuessSavesEnough) {
  OccupancyGrid grid = Room(60, 60);
  Box(grid, 25, 15, 35, 40);
  Box(grid, 10, 41, 50, 59, CellState::kUnknown);
  const Point2 a = grid.geometry().CellCenter({5, 45}), b = grid.geometry().CellCenter({55, 45});
  auto unknown_m = [&](const Path& path) {
    double m = 0.0;
    for (std::size_t i = 1; i < path.waypoints.size(); ++i) {
      const Point2 p = path.waypoints[i - 1], q = path.waypoints[i];
      const int n = 400;
      for (int k = 0; k < n; ++k) {
        if (grid.StateAt(p + ((k + 0.5) / n) * (q - p)) == CellState::kUnknown)
          m += Distance(p, q) / n;
      }
    }
    return m;
  };
  VisibilityPlanner plain;
  ASSERT_TRUE(plain.SetMap(grid));
  auto over = plain.Plan(a, b);
  ASSERT_TRUE(over);
  EXPECT_GT(unknown_m(over->path), 1.9);

  PlannerOptions o;
  o.unknown_cost = 3.0;
  VisibilityPlanner careful(o);
  ASSERT_TRUE(careful.SetMap(grid));
  auto under = careful.Plan(a, b);
  ASSERT_TRUE(under);
  EXPECT_LT(unknown_m(under->path), 0.01);
  EXPECT_GT(under->path.length_m, over->path.length_m + 1.0);
  EXPECT_TRUE(plain.IsPathFree(under->path));
  // Incremental updates keep the costs right: the unknown becomes known, the route over wins.
  OccupancyGrid seen = grid;
  Box(seen, 10, 41, 50, 59, CellState::kFree);
  ASSERT_TRUE(careful.UpdateMap(seen));
  auto over_again = careful.Plan(a, b);
  ASSERT_TRUE(over_again);
  EXPECT_NEAR(over_again->path.length_m, over->path.length_m, 1e-9);

  o.unknown_cost = 1.2;
  VisibilityPlanner bold(o);
  ASSERT_TRUE(bold.SetMap(grid));
  auto guess = bold.Plan(a, b);
  ASSERT_TRUE(guess);
  EXPECT_NEAR(guess->path.length_m, over->path.length_m, 1e-9);

  PlannerOptions bad;
  bad.unknown_cost = 0.5;
  VisibilityPlanner invalid(bad);
  EXPECT_EQ(invalid.SetMap(grid).error().code, ErrorCode::kInvalidArgument);
}

TEST(PlannerTest, UpdateMapGivesTheSameAnswersAsARebuild) {
  std::mt19937 rng(5);
  OccupancyGrid grid = Room(80, 60);
  std::uniform_int_distribution<int> ux(0, 75), uy(0, 55), us(0, 4);
  for (int i = 0; i < 15; ++i) {
    const int x = ux(rng), y = uy(rng);
    Box(grid, x, y, x + us(rng), y + us(rng));
  }
  VisibilityPlanner incremental;
  ASSERT_TRUE(incremental.SetMap(grid));
  std::uniform_real_distribution<double> px(-1.0, 3.0), py(2.0, 5.0);
  for (int step = 0; step < 20; ++step) {
    // Warm the link cache, then change a small area (add or clear obstacles).
    for (int q = 0; q < 3; ++q) (void)incremental.Plan({px(rng), py(rng)}, {px(rng), py(rng)});
    const int x = ux(rng), y = uy(rng);
    Box(grid, x, y, x + us(rng), y + us(rng),
        step % 3 == 2 ? CellState::kFree : CellState::kOccupied);
    ASSERT_TRUE(incremental.UpdateMap(grid));
    VisibilityPlanner fresh;
    ASSERT_TRUE(fresh.SetMap(grid));
    ASSERT_EQ(cv::countNonZero(incremental.CSpace().blocked != fresh.CSpace().blocked), 0);
    EXPECT_EQ(incremental.Stats().graph_nodes, fresh.Stats().graph_nodes);
    for (int q = 0; q < 5; ++q) {
      const Point2 a{px(rng), py(rng)}, b{px(rng), py(rng)};
      auto r1 = incremental.Plan(a, b);
      auto r2 = fresh.Plan(a, b);
      ASSERT_EQ(r1.has_value(), r2.has_value());
      if (r1) {
        EXPECT_NEAR(r1->path.length_m, r2->path.length_m, 1e-9);
      } else {
        EXPECT_EQ(r1.error().code, r2.error().code);
      }
    }
  }
}

// The goal's sweep is reused between queries to the same goal: after map changes (some next to
// the goal) the answers stay those of a fresh planner.
TEST(PlannerTest, ReplanningToTheSameGoalAfterUpdatesMatchesARebuild) {
  std::mt19937 rng(6);
  OccupancyGrid grid = Room(80, 60);
  VisibilityPlanner incremental;
  ASSERT_TRUE(incremental.SetMap(grid));
  const Point2 goal{2.5, 3.5};
  std::uniform_real_distribution<double> px(-1.0, 3.0), py(2.0, 5.0);
  std::uniform_int_distribution<int> ux(0, 75), uy(0, 55), near_x(50, 60), near_y(10, 20);
  int planned = 0;
  for (int step = 0; step < 16; ++step) {
    for (int q = 0; q < 3; ++q) (void)incremental.Plan({px(rng), py(rng)}, goal);
    const bool near = step % 2 == 0;
    const int x = near ? near_x(rng) : ux(rng), y = near ? near_y(rng) : uy(rng);
    Box(grid, x, y, x + 2, y + 2, step % 4 == 3 ? CellState::kFree : CellState::kOccupied);
    ASSERT_TRUE(incremental.UpdateMap(grid));
    VisibilityPlanner fresh;
    ASSERT_TRUE(fresh.SetMap(grid));
    for (int q = 0; q < 4; ++q) {
      const Point2 a{px(rng), py(rng)};
      auto r1 = incremental.Plan(a, goal);
      auto r2 = fresh.Plan(a, goal);
      ASSERT_EQ(r1.has_value(), r2.has_value()) << "step " << step;
      if (r1) {
        ++planned;
        EXPECT_NEAR(r1->path.length_m, r2->path.length_m, 1e-9) << "step " << step;
        EXPECT_TRUE(fresh.IsPathFree(r1->path)) << "step " << step;
      }
    }
  }
  EXPECT_GT(planned, 40);
}

TEST(PlannerTest, UpdateMapWithNewGeometryRebuilds) {
  VisibilityPlanner planner;
  ASSERT_TRUE(planner.SetMap(Room(40, 40)));
  OccupancyGrid bigger = Room(80, 40);
  ASSERT_TRUE(planner.UpdateMap(bigger));
  EXPECT_NEAR(planner.CSpace().geometry.width_m(), bigger.geometry().width_m(), 1e-9);
  EXPECT_TRUE(planner.Plan({-0.9, 2.1}, {2.9, 3.9}));
}

TEST(PlannerTest, InvalidOptionsAreRejected) {
  PlannerOptions o;
  o.unknown = "maybe";
  VisibilityPlanner planner(o);
  auto r = planner.SetMap(Room(10, 10));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find("maybe"), std::string::npos);
}

}  // namespace
}  // namespace floornav::planning
