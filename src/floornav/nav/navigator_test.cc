// The navigator's state machine, follower and sonar safety against fakes: a perfect unicycle
// for odometry, a sonar ring that sees circular obstacles, and (mostly) no camera, so the map
// stays unknown and is planned through as free space.
#include "floornav/nav/navigator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

#include "floornav/nav/grid_tools.h"
#include "floornav/sim/camera_model.h"
#include "floornav/sim/simulator.h"

namespace floornav::nav {
namespace {

using mapping::CellState;

struct Circle {
  Point2 c;
  double r;
};

std::vector<robot::SonarTransducer> Ring() {
  std::vector<robot::SonarTransducer> ring;
  for (int i = 0; i < 16; ++i) {
    const double a = DegToRad(-180.0 + 22.5 * i);
    ring.push_back({{0.2 * std::cos(a), 0.2 * std::sin(a), a}});
  }
  return ring;
}

class FakeWorld {
 public:
  explicit FakeWorld(Pose2 start = {}) : pose_(start) {}

  // Exact unicycle step; returns false (no motion) when the body would touch an obstacle.
  void Step(const VelocityCommand& c, double dt) {
    linear_mps_ = 0.0;
    if (wheels_blocked) return;
    Pose2 next = pose_;
    next.yaw_rad = NormalizeAngle(pose_.yaw_rad + c.angular_radps * dt);
    next.x += c.linear_mps * dt * std::cos(pose_.yaw_rad);
    next.y += c.linear_mps * dt * std::sin(pose_.yaw_rad);
    for (const Circle& o : obstacles) {
      if (Distance(next.translation(), o.c) < o.r + body_radius_m) {
        ++collisions;
        return;
      }
    }
    pose_ = next;
    linear_mps_ = c.linear_mps;
    time_s += dt;
  }

  robot::SonarScan Scan(const std::vector<robot::SonarTransducer>& ring) const {
    robot::SonarScan scan;
    scan.stamp = FromSeconds(time_s);
    for (const auto& t : ring) {
      const Pose2 s = pose_ * t.T_base_sonar;
      double best = scan.max_range_m;
      const Point2 d{std::cos(s.yaw_rad), std::sin(s.yaw_rad)};
      for (const Circle& o : obstacles) {
        const Point2 f = s.translation() - o.c;
        const double b = Dot(f, d);
        const double cc = SquaredNorm(f) - o.r * o.r;
        const double disc = b * b - cc;
        if (disc < 0) continue;
        const double tt = -b - std::sqrt(disc);
        if (tt > 0) best = std::min(best, tt);
      }
      scan.ranges_m.push_back(best);
    }
    return scan;
  }

  SensorInputs Inputs(const std::vector<robot::SonarTransducer>& ring, double now_s) const {
    SensorInputs in;
    in.now = FromSeconds(now_s);
    in.odometry.stamp = in.now;
    in.odometry.T_odom_base = pose_;
    in.odometry.linear_mps = linear_mps_;
    in.sonar = Scan(ring);
    return in;
  }

  const Pose2& pose() const { return pose_; }
  std::vector<Circle> obstacles;
  bool wheels_blocked = false;
  double body_radius_m = 0.25;
  int collisions = 0;
  double time_s = 0;

 private:
  Pose2 pose_;
  double linear_mps_ = 0.0;  // measured by the last step (0 when it did not move)
};

NavigatorOptions TestOptions() {
  NavigatorOptions o;
  o.recovery.stuck_window_s = 6.0;
  return o;
}

Navigator MakeNavigator(const NavigatorOptions& o = TestOptions()) {
  return Navigator(sim::TrueFloorCamera(sim::SimCameraOptions{}), o, Ring());
}

// Runs until the mode leaves the moving modes or max_s passes; returns the final mode.
struct RunStats {
  Mode mode = Mode::kIdle;
  double min_obstacle_clearance_m = 1e9;
  double max_linear_near_obstacle = 0.0;
  bool saw_recovery = false;
  double t = 0;
};

RunStats RunNavigator(Navigator& nav, FakeWorld& world, double max_s, double dt = 0.1,
                      double t0 = 0.0) {
  RunStats r;
  const auto ring = Ring();
  double t = t0;
  for (; t < t0 + max_s; t += dt) {
    const VelocityCommand c = nav.Update(world.Inputs(ring, t));
    const Mode m = nav.State().mode;
    if (m == Mode::kRecovering) r.saw_recovery = true;
    for (const Circle& o : world.obstacles) {
      const double d = Distance(world.pose().translation(), o.c) - o.r;
      r.min_obstacle_clearance_m = std::min(r.min_obstacle_clearance_m, d);
    }
    if (m == Mode::kReached || m == Mode::kFailed || m == Mode::kIdle) break;
    world.Step(c, dt);
  }
  r.mode = nav.State().mode;
  r.t = t;
  return r;
}

TEST(NavigatorTest, ReachesAGoalThroughUnknownSpace) {
  Navigator nav = MakeNavigator();
  FakeWorld world;
  nav.Update(world.Inputs(Ring(), 0.0));
  auto plan = nav.SetGoal({4.0, 2.0});
  ASSERT_TRUE(plan.has_value()) << plan.error().message;
  EXPECT_EQ(nav.State().mode, Mode::kGoTo);
  const RunStats r = RunNavigator(nav, world, 60.0);
  EXPECT_EQ(r.mode, Mode::kReached) << nav.State().status_text;
  EXPECT_LE(Distance(world.pose().translation(), {4.0, 2.0}),
            nav.options().follower.goal_tolerance_m + 0.05);
}

TEST(NavigatorTest, GoalHeadingIsReachedAfterThePosition) {
  Navigator nav = MakeNavigator();
  FakeWorld world;
  nav.Update(world.Inputs(Ring(), 0.0));
  ASSERT_TRUE(nav.SetGoal({2.0, 0.0}, kPi).has_value());
  const RunStats r = RunNavigator(nav, world, 60.0);
  ASSERT_EQ(r.mode, Mode::kReached);
  EXPECT_LE(std::abs(AngleDifference(world.pose().yaw_rad, kPi)),
            nav.options().follower.goal_yaw_tolerance_rad + 0.05);
}

TEST(NavigatorTest, StopsForAnObstacleAheadAndNeverTouchesIt) {
  Navigator nav = MakeNavigator();
  FakeWorld world;
  world.obstacles.push_back({{2.0, 0.0}, 0.25});  // a person standing in the way
  nav.Update(world.Inputs(Ring(), 0.0));
  ASSERT_TRUE(nav.SetGoal({4.0, 0.0}).has_value());
  const RunStats r = RunNavigator(nav, world, 90.0);
  EXPECT_EQ(world.collisions, 0);
  EXPECT_GT(r.min_obstacle_clearance_m, 0.2);
  EXPECT_GE(nav.State().timings.sonar_stops, 1);
  // The obstacle stayed: it went into the map and the robot drove around it.
  EXPECT_GE(nav.State().timings.sonar_obstacles, 1);
  EXPECT_EQ(r.mode, Mode::kReached) << nav.State().status_text;
}

TEST(NavigatorTest, WaitsForAPersonWhoWalksAwayThenContinues) {
  NavigatorOptions o = TestOptions();
  o.safety.blocked_wait_s = 100.0;  // never marks: only waits
  Navigator nav = MakeNavigator(o);
  FakeWorld world;
  world.obstacles.push_back({{1.5, 0.0}, 0.25});
  nav.Update(world.Inputs(Ring(), 0.0));
  ASSERT_TRUE(nav.SetGoal({4.0, 0.0}).has_value());
  RunStats first = RunNavigator(nav, world, 8.0);
  EXPECT_EQ(first.mode, Mode::kGoTo);
  EXPECT_TRUE(nav.State().front_blocked);
  EXPECT_LT(world.pose().x, 1.5 - 0.25 - 0.2);
  world.obstacles.clear();  // the person walks away
  const RunStats r = RunNavigator(nav, world, 60.0, 0.1, first.t);
  EXPECT_EQ(r.mode, Mode::kReached) << nav.State().status_text;
  EXPECT_EQ(world.collisions, 0);
}

// A person in the robot's lane at its bumper, walking at it, who steps forward whenever the
// robot gives ground and, blocked, waits 5 s before turning back (the simulator's people do the
// same). The goal lies behind the robot: it cannot turn with the person that close, and every
// escape move or back-off lets the person follow. Standing still is what frees it.
struct PersonAtTheBumperResult {
  Mode mode = Mode::kIdle;
  std::int64_t give_ways = 0;
  std::int64_t recoveries = 0;
  int collisions = 0;
  double min_gap_m = 1e9;  // person's surface to the robot's body circle
  std::string status;
};

PersonAtTheBumperResult RunPersonAtTheBumper(const NavigatorOptions& o) {
  Navigator nav = MakeNavigator(o);
  FakeWorld world;
  const double person_r = 0.25, keep_m = 0.21 + 0.08 + person_r;  // centre to axle when waiting
  Point2 person{keep_m + 0.01, 0.0};
  double direction = -1.0, waited_s = 0.0;
  const auto ring = Ring();
  nav.Update(world.Inputs(ring, 0.0));
  EXPECT_TRUE(nav.SetGoal({-3.0, 0.0}).has_value());
  PersonAtTheBumperResult r;
  for (double t = 0.1; t < 120.0; t += 0.1) {
    world.obstacles = {{person, person_r}};
    const VelocityCommand c = nav.Update(world.Inputs(ring, t));
    const Mode m = nav.State().mode;
    if (m == Mode::kReached || m == Mode::kFailed) break;
    world.Step(c, 0.1);
    // Walks 0.07 m a step, or as far as keeps keep_m from the robot's axle; waits when that is
    // (next to) nothing.
    const Point2 robot = world.pose().translation();
    double step = 0.07;
    while (step > 0.0 && Distance({person.x + direction * step, person.y}, robot) < keep_m)
      step -= 0.005;
    if (step < 0.004) {
      waited_s += 0.1;
      if (waited_s >= 5.0) {
        direction = -direction;
        waited_s = 0.0;
      }
    } else {
      person.x += direction * step;
      waited_s = 0.0;
    }
    r.min_gap_m = std::min(
        r.min_gap_m, Distance(person, world.pose().translation()) - person_r - world.body_radius_m);
  }
  r.mode = nav.State().mode;
  r.give_ways = nav.State().timings.give_ways;
  r.recoveries = nav.State().timings.recoveries;
  r.collisions = world.collisions;
  r.status = nav.State().status_text;
  return r;
}

TEST(NavigatorTest, StandsStillForAPersonWhoFollowsEveryBackOffThenGoes) {
  const PersonAtTheBumperResult r = RunPersonAtTheBumper(TestOptions());
  EXPECT_EQ(r.mode, Mode::kReached) << r.status;
  EXPECT_EQ(r.give_ways, 1);
  EXPECT_EQ(r.recoveries, 0);  // it waited the person out: no back-off drew them after it
  EXPECT_EQ(r.collisions, 0);
  EXPECT_GT(r.min_gap_m, -0.05);  // the body circle is wider than the footprint's sides

  // Without giving way the robot keeps edging back, the person keeps following, and only the
  // back-off recoveries (which fail the goal after recovery.max_consecutive) get it round.
  NavigatorOptions never = TestOptions();
  never.safety.give_way_s = 0.0;
  const PersonAtTheBumperResult without = RunPersonAtTheBumper(never);
  EXPECT_EQ(without.give_ways, 0);
  EXPECT_GE(without.recoveries, 2);
  EXPECT_EQ(without.collisions, 0);
}

// The sonar clears the live map inside its cones (what the camera mapped and is gone: a person
// who walked through a door) but never marks it; mapping.use_sonar votes the echoes in too.
TEST(NavigatorTest, TheSonarClearsTheLiveMapButNeverMarksIt) {
  auto map_after_scans = [](const NavigatorOptions& o) {
    Navigator nav = MakeNavigator(o);
    FakeWorld world;
    world.obstacles.push_back({{1.5, 0.0}, 0.25});
    for (int i = 0; i < 5; ++i) nav.Update(world.Inputs(Ring(), 0.1 * i));
    return nav.Map().ToOccupancyGrid();
  };
  const Point2 before{0.8, 0.0}, echo{1.26, 0.0}, behind{1.8, 0.0};
  NavigatorOptions o = TestOptions();
  ASSERT_TRUE(o.sonar_clearing);  // the default
  const mapping::OccupancyGrid cleared = map_after_scans(o);
  EXPECT_EQ(cleared.StateAt(before), mapping::CellState::kFree);
  EXPECT_NE(cleared.StateAt(echo), mapping::CellState::kOccupied);
  EXPECT_EQ(cleared.StateAt(behind), mapping::CellState::kUnknown);
  o.sonar_clearing = false;
  EXPECT_EQ(map_after_scans(o).StateAt(before), mapping::CellState::kUnknown);
  o.mapping.use_sonar = true;
  const mapping::OccupancyGrid voted = map_after_scans(o);
  EXPECT_EQ(voted.StateAt(before), mapping::CellState::kFree);
  EXPECT_EQ(voted.StateAt(echo), mapping::CellState::kOccupied);
}

// A thin post between the sonar beams, in the body's way: the robot drives into it. With the
// stall detection it stops within stall_time_s of pressing it (the wheels do not move), marks
// the spot, backs off and goes round; without it, it presses on until the stuck clock.
TEST(NavigatorTest, AStalledRobotMarksTheSpotBacksOffAndGoesRound) {
  auto run = [](const NavigatorOptions& o) {
    Navigator nav = MakeNavigator(o);
    FakeWorld world;
    world.obstacles.push_back({{1.2, 0.05}, 0.02});
    EXPECT_EQ(world.Scan(Ring()).ranges_m[8], 5.0);  // the straight-ahead beam misses it
    nav.Update(world.Inputs(Ring(), 0.0));
    EXPECT_TRUE(nav.SetGoal({3.0, 0.0}).has_value());
    const RunStats r = RunNavigator(nav, world, 60.0);
    return std::tuple{r.mode, world.collisions, nav.State().timings.stalls};
  };
  NavigatorOptions o = TestOptions();
  const auto [mode, pressed_steps, stalls] = run(o);
  EXPECT_EQ(mode, Mode::kReached);
  EXPECT_GE(stalls, 1);
  EXPECT_LE(pressed_steps, 8);  // 0.1 s steps: measured 6
  o.safety.stall_time_s = 0.0;
  const auto [mode_off, pressed_off, stalls_off] = run(o);
  EXPECT_EQ(stalls_off, 0);
  EXPECT_GT(pressed_off, 3 * pressed_steps);
}

TEST(NavigatorTest, PauseStopsAndResumeContinues) {
  Navigator nav = MakeNavigator();
  FakeWorld world;
  nav.Update(world.Inputs(Ring(), 0.0));
  ASSERT_TRUE(nav.SetGoal({3.0, 0.0}).has_value());
  RunNavigator(nav, world, 3.0);
  nav.Pause();
  EXPECT_EQ(nav.State().mode, Mode::kPaused);
  const VelocityCommand c = nav.Update(world.Inputs(Ring(), 3.1));
  EXPECT_EQ(c, VelocityCommand{});
  nav.Resume();
  const RunStats r = RunNavigator(nav, world, 60.0, 0.1, 3.2);
  EXPECT_EQ(r.mode, Mode::kReached);
}

TEST(NavigatorTest, GoalInsideAKnownWallIsRejectedAsGoalBlocked) {
  Navigator nav = MakeNavigator();
  mapping::OccupancyGrid reference(mapping::GridGeometry{100, 100, 0.05, {-2.5, -2.5}},
                                   CellState::kFree);
  for (int y = 0; y < 100; ++y)
    for (int x = 70; x < 80; ++x) reference.set(x, y, CellState::kOccupied);  // x in [1, 1.5)
  nav.SetReferenceMap(reference);
  FakeWorld world;
  nav.Update(world.Inputs(Ring(), 0.0));
  auto plan = nav.SetGoal({1.25, 0.0});
  ASSERT_FALSE(plan.has_value());
  EXPECT_EQ(plan.error().code, ErrorCode::kGoalBlocked);
  EXPECT_EQ(nav.State().mode, Mode::kFailed);
  EXPECT_EQ(nav.Update(world.Inputs(Ring(), 0.1)), VelocityCommand{});
}

// A closed 5 m x 5 m room cut by a wall at x in [1, 1.5) with a 0.65 m door around y = 0:
// narrower than the planner's robot with its 0.08 m margins (0.66 m), wide enough with the
// 0.04 m squeeze margins (0.58 m, plus a C-space cell) and the default 0 m.
mapping::OccupancyGrid WallWithANarrowDoor() {
  mapping::OccupancyGrid reference(mapping::GridGeometry{100, 100, 0.05, {-2.5, -2.5}},
                                   CellState::kFree);
  for (int i = 0; i < 100; ++i)
    for (int j : {0, 99}) {
      reference.set(i, j, CellState::kOccupied);
      reference.set(j, i, CellState::kOccupied);
    }
  for (int y = 0; y < 100; ++y) {
    if (y >= 43 && y < 56) continue;  // y in [-0.35, 0.3)
    for (int x = 70; x < 80; ++x) reference.set(x, y, CellState::kOccupied);
  }
  return reference;
}

TEST(NavigatorTest, ANarrowDoorIsPlannedWithTheSqueezeMarginAndOnlyThen) {
  NavigatorOptions o = TestOptions();
  o.replanning.squeeze_margin_m = -1.0;  // never
  Navigator strict = MakeNavigator(o);
  strict.SetReferenceMap(WallWithANarrowDoor());
  FakeWorld world;
  strict.Update(world.Inputs(Ring(), 0.0));
  auto refused = strict.SetGoal({2.0, 0.0});
  ASSERT_FALSE(refused.has_value());
  EXPECT_EQ(refused.error().code, ErrorCode::kNoPath);

  o.replanning.squeeze_margin_m = 0.04;
  Navigator nav = MakeNavigator(o);
  nav.SetReferenceMap(WallWithANarrowDoor());
  nav.Update(world.Inputs(Ring(), 0.0));
  auto plan = nav.SetGoal({2.0, 0.0});
  ASSERT_TRUE(plan.has_value()) << plan.error().message;
  EXPECT_NE(nav.State().status_text.find("planned with 0.04 m"), std::string::npos)
      << nav.State().status_text;
  const RunStats r = RunNavigator(nav, world, 30.0);
  EXPECT_EQ(r.mode, Mode::kReached);
  EXPECT_EQ(world.collisions, 0);

  Navigator tight = MakeNavigator();  // the default squeeze margin, 0 m
  tight.SetReferenceMap(WallWithANarrowDoor());
  FakeWorld world2;
  tight.Update(world2.Inputs(Ring(), 0.0));
  ASSERT_TRUE(tight.SetGoal({2.0, 0.0}).has_value());
  EXPECT_NE(tight.State().status_text.find("planned with 0.00 m"), std::string::npos)
      << tight.State().status_text;
  EXPECT_EQ(RunNavigator(tight, world2, 30.0).mode, Mode::kReached);
  EXPECT_EQ(world2.collisions, 0);
}

// Two 2.4 m x 2.4 m rooms side by side, joined by a door `door_m` wide in the wall x = 2.4
// around y = 0; no person. The robot starts in the middle of the west room, facing the door.
sim::World TwoRoomsJoinedByADoor(double door_m) {
  sim::World w = sim::MakeOfficeWorld();  // its floor, materials and lighting
  w.name = "two rooms";
  w.walls.clear();
  w.boxes.clear();
  w.cylinders.clear();
  w.tables.clear();
  w.people.clear();
  w.goals.clear();
  w.floor_squares.clear();
  w.lighting.lights.clear();
  const double h = door_m / 2;
  w.walls.push_back(
      {.points = {{2.4, h}, {2.4, 1.2}, {0.0, 1.2}, {0.0, -1.2}, {2.4, -1.2}, {2.4, -h}}});
  w.walls.push_back({.points = {{2.4, 1.2}, {4.8, 1.2}, {4.8, -1.2}, {2.4, -1.2}}});
  w.bounds_min = {-1.0, -2.2};
  w.bounds_max = {5.8, 2.2};
  w.start = {1.2, 0.0, 0.0};
  return w;
}

struct DoorRun {
  Mode mode = Mode::kIdle;
  int collisions = 0;
  bool squeezed = false;  // a status said the path was planned with the squeeze margin
};

// The navigator driving the simulated robot (exact odometry) from the west room to the middle
// of the east one, for at most max_s.
DoorRun DriveThroughTheDoor(const NavigatorOptions& o, double door_m, double max_s) {
  sim::SimulatorOptions so;
  so.odometry = {};
  sim::Simulator sim(TwoRoomsJoinedByADoor(door_m), so);
  Navigator nav(sim::TrueFloorCamera(so.camera), o, sim.SonarLayout());
  nav.Update({sim.Now(), *sim.ReadOdometry(), std::nullopt, std::nullopt});
  nav.SetPose(sim.TruePose());
  DoorRun run;
  (void)nav.SetGoal({3.6, 0.0});
  for (int i = 0; sim.TimeS() < max_s; ++i) {
    SensorInputs in{sim.Now(), *sim.ReadOdometry(), *sim.ReadSonar(), std::nullopt};
    if (i % 2 == 0) in.frame = *sim.Capture();
    const VelocityCommand c = nav.Update(in);
    if (nav.State().status_text.find("planned with") != std::string::npos) run.squeezed = true;
    run.mode = nav.State().mode;
    if (run.mode == Mode::kReached || run.mode == Mode::kFailed) break;
    (void)sim.SetVelocity(c.linear_mps, c.angular_radps);
    sim.Step(FromSeconds(0.1));
  }
  run.collisions = sim.CollisionCount();
  return run;
}

// A 0.75 m door seen by the camera alone: mapped a little narrow, it is closed to the planner's
// robot with its 0.08 m margins (0.66 m) and open with live_squeeze_margin_m 0 (0.5 m, the
// default). Measured in this world: a 0.8 m door behaves the same; 0.6-0.7 m ones stay out of
// reach even squeezed (the goal fails, without a collision).
TEST(NavigatorTest, WithoutAReferenceMapANarrowDoorIsSqueezedThroughOnlyWhenAsked) {
  NavigatorOptions o = TestOptions();
  o.replanning.live_squeeze_margin_m = -1.0;  // never
  const DoorRun strict = DriveThroughTheDoor(o, 0.75, 90.0);
  EXPECT_EQ(strict.mode, Mode::kFailed);
  EXPECT_FALSE(strict.squeezed);
  EXPECT_EQ(strict.collisions, 0);
  const DoorRun squeezed = DriveThroughTheDoor(TestOptions(), 0.75, 90.0);  // the default, 0 m
  EXPECT_EQ(squeezed.mode, Mode::kReached);
  EXPECT_TRUE(squeezed.squeezed);
  EXPECT_EQ(squeezed.collisions, 0);
}

TEST(NavigatorTest, StuckRobotRecoversThenFailsWithoutDeadlock) {
  NavigatorOptions o = TestOptions();
  o.recovery.max_consecutive = 2;
  o.recovery.step_timeout_s = 3.0;
  Navigator nav = MakeNavigator(o);
  FakeWorld world;
  world.wheels_blocked = true;
  nav.Update(world.Inputs(Ring(), 0.0));
  ASSERT_TRUE(nav.SetGoal({3.0, 0.0}).has_value());
  const RunStats r = RunNavigator(nav, world, 300.0);
  EXPECT_TRUE(r.saw_recovery);
  EXPECT_EQ(r.mode, Mode::kFailed);
  EXPECT_LT(r.t, 300.0);
  EXPECT_GE(nav.State().timings.recoveries, 2);
}

TEST(NavigatorTest, SetPoseMovesMapToOdomNotOdometry) {
  Navigator nav = MakeNavigator();
  FakeWorld world(Pose2{1.0, 1.0, 0.5});
  nav.Update(world.Inputs(Ring(), 0.0));
  nav.SetPose({5.0, -2.0, 1.0});
  const NavigatorState s = nav.State();
  EXPECT_NEAR(s.T_map_base.x, 5.0, 1e-9);
  EXPECT_NEAR(s.T_map_base.yaw_rad, 1.0, 1e-9);
  EXPECT_NEAR(s.T_odom_base.x, 1.0, 1e-9);  // odometry untouched
  const Pose2 composed = s.T_map_odom * s.T_odom_base;
  EXPECT_NEAR(composed.y, -2.0, 1e-9);
  EXPECT_NEAR(s.home.x, 5.0, 1e-9);
}

TEST(NavigatorTest, ReturnHomeDrivesBackToTheStart) {
  Navigator nav = MakeNavigator();
  FakeWorld world;
  nav.Update(world.Inputs(Ring(), 0.0));
  ASSERT_TRUE(nav.SetGoal({3.0, 1.0}).has_value());
  RunStats r = RunNavigator(nav, world, 60.0);
  ASSERT_EQ(r.mode, Mode::kReached);
  nav.ReturnHome();
  EXPECT_EQ(nav.State().mode, Mode::kReturnHome);
  r = RunNavigator(nav, world, 60.0, 0.1, r.t + 0.1);
  EXPECT_EQ(r.mode, Mode::kReached);
  EXPECT_LE(Norm(world.pose().translation()), 0.25);
}

TEST(NavigatorTest, NonFiniteInputsStopTheRobot) {
  Navigator nav = MakeNavigator();
  SensorInputs in;
  in.odometry.T_odom_base = {std::nan(""), 0, 0};
  EXPECT_EQ(nav.Update(in), VelocityCommand{});
  EXPECT_FALSE(nav.SetGoal({std::nan(""), 0}).has_value());
}

TEST(NavigatorTest, LocalizeGloballyNeedsAReferenceMap) {
  Navigator nav = MakeNavigator();
  EXPECT_FALSE(nav.LocalizeGlobally());
  EXPECT_FALSE(nav.Relocalize().has_value());
}

TEST(NavigatorTest, KidnappedRobotTurnsAFullCircleInPlaceThenFailsAfterTheTimeout) {
  // No camera: the local map stays empty, no match can succeed. The robot must turn in place
  // (never drive blind), keep the goal pending, and give up after the timeout with a reason.
  NavigatorOptions o = TestOptions();
  o.relocalization.global_timeout_s = 30.0;
  Navigator nav = MakeNavigator(o);
  nav.SetReferenceMap(
      mapping::OccupancyGrid(mapping::GridGeometry{40, 40, 0.05, {-1, -1}}, CellState::kFree));
  FakeWorld world;
  nav.Update(world.Inputs(Ring(), 0.0));
  ASSERT_TRUE(nav.LocalizeGlobally());
  ASSERT_TRUE(nav.SetGoal({3.0, 0.0}).has_value());
  EXPECT_EQ(nav.State().mode, Mode::kLocalizing);
  const auto ring = Ring();
  double turned = 0.0, max_linear = 0.0, t = 0.1;
  for (; t < 60.0 && nav.State().mode == Mode::kLocalizing; t += 0.1) {
    const VelocityCommand c = nav.Update(world.Inputs(ring, t));
    turned += std::abs(c.angular_radps) * 0.1;
    max_linear = std::max(max_linear, std::abs(c.linear_mps));
    world.Step(c, 0.1);
  }
  EXPECT_EQ(nav.State().mode, Mode::kFailed);
  EXPECT_NE(nav.State().status_text.find("not localized"), std::string::npos)
      << nav.State().status_text;
  EXPECT_NEAR(t, 30.0, 1.0);
  EXPECT_GE(turned, 2 * kPi);
  EXPECT_EQ(max_linear, 0.0);  // nothing known to be free: it never drove
  EXPECT_FALSE(nav.State().localized);
}

TEST(NavigatorTest, ARobotRelocalizingFromItsEstimateKeepsItWhenNoPoseIsAccepted) {
  // No camera: no match can succeed. The robot lost after a failed goal turns, gives up after
  // the timeout and goes on with the estimate it had (localized, the map where it put it).
  NavigatorOptions o = TestOptions();
  o.relocalization.global_timeout_s = 20.0;
  Navigator nav = MakeNavigator(o);
  FakeWorld world;
  nav.Update(world.Inputs(Ring(), 0.0));
  nav.SetPose({1.0, 0.5, 0.3});
  EXPECT_FALSE(nav.RelocalizeFromEstimate());  // no reference map yet
  nav.SetReferenceMap(
      mapping::OccupancyGrid(mapping::GridGeometry{40, 40, 0.05, {-1, -1}}, CellState::kFree));
  const Pose2 T_map_odom_before = nav.State().T_map_odom;
  ASSERT_TRUE(nav.RelocalizeFromEstimate());
  EXPECT_EQ(nav.State().mode, Mode::kLocalizing);
  EXPECT_FALSE(nav.State().localized);
  const auto ring = Ring();
  double t = 0.1;
  for (; t < 40.0 && nav.State().mode == Mode::kLocalizing; t += 0.1) {
    const VelocityCommand c = nav.Update(world.Inputs(ring, t));
    world.Step(c, 0.1);
  }
  const NavigatorState s = nav.State();
  EXPECT_EQ(s.mode, Mode::kFailed);
  EXPECT_NE(s.status_text.find("kept the dead-reckoned estimate"), std::string::npos)
      << s.status_text;
  EXPECT_TRUE(s.localized);
  EXPECT_NEAR(s.T_map_odom.x, T_map_odom_before.x, 1e-9);
  EXPECT_NEAR(s.T_map_odom.y, T_map_odom_before.y, 1e-9);
  EXPECT_NEAR(s.T_map_odom.yaw_rad, T_map_odom_before.yaw_rad, 1e-9);
}

// A post just inside the circle the rear corners sweep when the robot turns in place (its
// round fake body never touches it, the real rectangular one would): the robot must not turn
// its corner into it. The goal behind-left asks for a left turn that swings the rear right
// corner past the post.
TEST(NavigatorTest, NeverTurnsInPlaceWhereTheSweptCornerHitsAnObstacle) {
  Navigator nav = MakeNavigator();
  FakeWorld world;
  const Circle post{{-0.05, -0.39}, 0.08};
  world.obstacles.push_back(post);
  const SafetyOptions& so = nav.options().safety;
  auto clearance = [&] {
    const Point2 c = Inverse(world.pose()) * post.c;
    return FootprintDistance(c, so) - post.r;  // exact enough: the post is beside an edge
  };
  nav.Update(world.Inputs(Ring(), 0.0));
  ASSERT_TRUE(nav.SetGoal({-2.0, 1.0}).has_value());
  const auto ring = Ring();
  double min_clearance = clearance();
  Mode mode = Mode::kGoTo;
  for (double t = 0.1; t < 60.0; t += 0.1) {
    const VelocityCommand c = nav.Update(world.Inputs(ring, t));
    mode = nav.State().mode;
    if (mode == Mode::kReached || mode == Mode::kFailed) break;
    world.Step(c, 0.1);
    min_clearance = std::min(min_clearance, clearance());
  }
  EXPECT_EQ(mode, Mode::kReached) << nav.State().status_text;
  EXPECT_GT(min_clearance, 0.02);
}

TEST(NavigatorTest, ExplorationLooksAroundBeforeCallingAnEmptyMapComplete) {
  // No camera frames and no sonar clearing: the map stays empty, so no frontier ever appears.
  // The exploration must not end at once: it turns a full circle first, then says it is
  // complete.
  NavigatorOptions o = TestOptions();
  o.sonar_clearing = false;
  Navigator nav = MakeNavigator(o);
  FakeWorld world;
  nav.Update(world.Inputs(Ring(), 0.0));
  nav.Explore();
  const RunStats r = RunNavigator(nav, world, 60.0);
  EXPECT_TRUE(r.saw_recovery);
  EXPECT_EQ(r.mode, Mode::kReached) << nav.State().status_text;
  EXPECT_NE(nav.State().status_text.find("exploration complete"), std::string::npos);
  EXPECT_GT(r.t, 2 * kPi / nav.options().recovery.look_around_radps - 1.0);
  EXPECT_EQ(world.collisions, 0);
}

// Whether the free cell of `map` at p has an unknown 4-neighbour (outside the grid is unknown).
bool OnTheFrontier(const mapping::OccupancyGrid& map, Point2 p) {
  const auto& g = map.geometry();
  const mapping::CellIndex c = g.CellAt(p);
  if (!g.Contains(c) || map.at(c) != CellState::kFree) return false;
  for (const mapping::CellIndex n :
       {mapping::CellIndex{c.x + 1, c.y}, mapping::CellIndex{c.x - 1, c.y},
        mapping::CellIndex{c.x, c.y + 1}, mapping::CellIndex{c.x, c.y - 1}})
    if (!g.Contains(n) || map.at(n) == CellState::kUnknown) return true;
  return false;
}

// Every sensor of `sim` now: odometry, sonar and a camera frame.
SensorInputs ReadAllSensors(sim::Simulator& sim) {
  SensorInputs in;
  in.now = sim.Now();
  in.odometry = *sim.ReadOdometry();
  in.sonar = *sim.ReadSonar();
  in.frame = *sim.Capture();
  return in;
}

// A navigator with options `o` on `sim`'s true camera, told its true pose and exploring.
Navigator ExploringFromTheTruePose(sim::Simulator& sim, const sim::SimulatorOptions& so,
                                   const NavigatorOptions& o) {
  Navigator nav(sim::TrueFloorCamera(so.camera), o, sim.SonarLayout());
  nav.Update({sim.Now(), *sim.ReadOdometry(), std::nullopt, std::nullopt});
  nav.SetPose(sim.TruePose());
  nav.Explore();
  return nav;
}

TEST(NavigatorTest, ExploringTheOfficePublishesItsFrontiersAndTheChosenView) {
  sim::SimulatorOptions so;
  const sim::World world = sim::MakeOfficeWorld();
  sim::Simulator sim(world, so);
  Navigator nav = ExploringFromTheTruePose(sim, so, TestOptions());
  EXPECT_EQ(nav.State().exploration, nullptr);  // nothing chosen yet
  // Explore until the second view is chosen (the picture is rebuilt then), at most 60 s.
  std::shared_ptr<const ExplorePicture> first, pic;
  for (int i = 0; i < 300; ++i) {
    const VelocityCommand cmd = nav.Update(ReadAllSensors(sim));
    const NavigatorState st = nav.State();
    if (st.exploration && st.exploration->view) {
      if (!first) first = st.exploration;
      if (st.exploration != first) {
        pic = st.exploration;
        break;
      }
    }
    (void)sim.SetVelocity(cmd.linear_mps, cmd.angular_radps);
    sim.Step(FromSeconds(0.2));
  }
  ASSERT_NE(pic, nullptr) << nav.State().status_text;
  EXPECT_EQ(nav.State().mode, Mode::kExplore);
  // The picture of this cycle's map (frames are integrated before the view is chosen).
  const mapping::OccupancyGrid map = nav.Map().ToOccupancyGrid();
  const mapping::OccupancyGrid truth = sim::RasterizeWorld(world, 0.05);
  ASSERT_TRUE(pic->view);
  const Point2 viewpoint = pic->view->pose.translation();
  EXPECT_EQ(map.StateAt(viewpoint), CellState::kFree);
  EXPECT_EQ(truth.StateAt(viewpoint), CellState::kFree);
  EXPECT_GT(pic->view->gain_m2, nav.options().explore.min_gain_m2 - 1e-9);
  EXPECT_FALSE(pic->view_outline.empty());
  ASSERT_FALSE(pic->frontiers.empty());
  EXPECT_EQ(pic->frontiers_total, nav.State().frontiers);
  int cells = 0;
  for (const PictureFrontier& f : pic->frontiers) {
    EXPECT_GE(f.size_cells, nav.options().explore.min_frontier_cells);
    for (Point2 c : f.cells) {
      EXPECT_TRUE(OnTheFrontier(map, c)) << "(" << c.x << ", " << c.y << ")";
      ++cells;
    }
  }
  EXPECT_GT(cells, 0);
  ASSERT_GE(pic->view_frontier, 0);
  ASSERT_LT(pic->view_frontier, static_cast<int>(pic->frontiers.size()));
  const PictureFrontier& looked_at = pic->frontiers[pic->view_frontier];
  EXPECT_EQ(looked_at.fate, FrontierFate::kOpen);
  const bool some_cell_in_range =
      std::any_of(looked_at.cells.begin(), looked_at.cells.end(),
                  [&](Point2 c) { return Distance(c, viewpoint) < 4.0; });
  EXPECT_TRUE(some_cell_in_range);
  // A goal is not an exploration: the picture goes.
  ASSERT_TRUE(nav.SetGoal(sim.TruePose().translation()));
  EXPECT_EQ(nav.State().exploration, nullptr);
}

TEST(NavigatorTest, AnOverdueViewIsGivenUp) {
  // With a half-second budget per view, the first view more than a metre away cannot be
  // reached in time: it is given up (a viewpoint no plan reached) and another is chosen.
  sim::SimulatorOptions so;
  const sim::World world = sim::MakeOfficeWorld();
  sim::Simulator sim(world, so);
  NavigatorOptions o = TestOptions();
  o.explore.view_timeout_s = 0.5;
  o.explore.view_timeout_s_per_m = 0.0;
  Navigator nav = ExploringFromTheTruePose(sim, so, o);
  std::optional<Point2> far_view;
  bool given_up = false;
  for (int i = 0; i < 300 && !given_up; ++i) {
    const VelocityCommand cmd = nav.Update(ReadAllSensors(sim));
    const NavigatorState st = nav.State();
    if (st.exploration && st.exploration->view && !far_view && st.exploration->view->path_m > 1.0)
      far_view = st.exploration->view->pose.translation();
    if (far_view && st.exploration) {
      const auto& u = st.exploration->unreachable;
      given_up =
          std::any_of(u.begin(), u.end(), [&](Point2 p) { return Distance(p, *far_view) < 1e-9; });
    }
    (void)sim.SetVelocity(cmd.linear_mps, cmd.angular_radps);
    sim.Step(FromSeconds(0.2));
  }
  ASSERT_TRUE(far_view.has_value()) << nav.State().status_text;
  EXPECT_TRUE(given_up) << nav.State().status_text;
  EXPECT_EQ(nav.State().mode, Mode::kExplore) << nav.State().status_text;
}

struct TurnResult {
  NavigatorTimings timings;
  double heading_error_rad = 0.0;  // estimate - truth at the end
  MapAccuracy map;
};

// A robot turning in place at `rate` in the office world for `frames` camera frames, one every
// 0.2 s; odometry exact but for `wheel_base_scale_error`, reporting `rate` as its yaw rate.
// `start`: default the world's start in the corridor; a start in a room also clears the
// corridor's walking person. `true_map_as_reference`: the true map is set as the reference map.
TurnResult TurnInTheOffice(const NavigatorOptions& o, double rate, int frames,
                           double wheel_base_scale_error = 0.0,
                           std::optional<Pose2> start = std::nullopt,
                           bool true_map_as_reference = false) {
  sim::SimulatorOptions so;
  so.odometry = {};
  so.odometry.wheel_base_scale_error = wheel_base_scale_error;
  sim::World world = sim::MakeOfficeWorld();
  if (start) {
    world.start = *start;
    world.people.clear();
  }
  sim::Simulator sim(world, so);
  Navigator nav(sim::TrueFloorCamera(so.camera), o, sim.SonarLayout());
  nav.Update({sim.Now(), *sim.ReadOdometry(), std::nullopt, std::nullopt});
  nav.SetPose(sim.TruePose());
  if (true_map_as_reference) nav.SetReferenceMap(sim::RasterizeWorld(world, 0.05));
  for (int i = 0; i < frames; ++i) {
    SensorInputs in = ReadAllSensors(sim);
    in.odometry.angular_radps = rate;
    nav.Update(in);
    (void)sim.SetVelocity(0.0, rate);
    sim.Step(FromSeconds(0.2));
  }
  nav.Update({sim.Now(), *sim.ReadOdometry(), std::nullopt, std::nullopt});
  const NavigatorState st = nav.State();
  return {st.timings, AngleDifference(st.T_map_base.yaw_rad, sim.TruePose().yaw_rad),
          CompareMaps(nav.Map().ToOccupancyGrid(), sim::RasterizeWorld(world, 0.05))};
}

TEST(NavigatorTest, TurnRateGateSkipsTheTrackerOnlyInFastTurns) {
  NavigatorOptions o = TestOptions();
  o.floor_odometry.enabled = false;  // the gate spares frames whose motion it measured
  o.tracking.max_turn_rate_radps = 0.3;
  const NavigatorTimings fast = TurnInTheOffice(o, 0.8, 10).timings;
  const NavigatorTimings slow = TurnInTheOffice(o, 0.2, 10).timings;
  EXPECT_EQ(fast.frames, 10);
  EXPECT_EQ(fast.track_matches, 0);
  EXPECT_GE(slow.track_matches, 9);
  o.tracking.max_turn_rate_radps = 0.0;  // the default: every frame is matched
  EXPECT_GE(TurnInTheOffice(o, 0.8, 10).timings.track_matches, 9);
}

// Turning in place in the office corridor, 0.7 m from its wall, exact odometry. While the wall
// fills the bottom of the image, the segmentation's floor reference holds wall: the wall is
// taken for floor (free votes behind it) and the feet land 0.1-0.15 m behind it.
const Pose2 kFacingTheCorridorWall{9.78, 7.81, 0.448};

TEST(NavigatorTest, FramesFacingAWallCloseUpAreNeitherIntegratedNorMatched) {
  NavigatorOptions o = TestOptions();
  o.tracking.enabled = false;  // the map from the true poses
  o.sonar_clearing = false;    // the camera's map alone
  const TurnResult skipped = TurnInTheOffice(o, 1.0, 15, 0.0, kFacingTheCorridorWall);
  EXPECT_GT(skipped.timings.frames_facing_obstacle, 0);
  EXPECT_LT(skipped.timings.frames_facing_obstacle, 15);  // the frames facing away are used
  EXPECT_GT(skipped.map.free_precision, 0.99);
  o.skip_frames_facing_obstacle = false;
  const TurnResult used = TurnInTheOffice(o, 1.0, 15, 0.0, kFacingTheCorridorWall);
  EXPECT_EQ(used.timings.frames_facing_obstacle, 0);
  EXPECT_LT(used.map.free_precision, 0.97);  // measured 0.955 against 0.999

  // Matching those frames turns the heading wrong: 0.06 rad in 3 rad (0.25 rad while the
  // segmentation's column median could still paint floor over narrow non-floor columns).
  o.tracking.enabled = true;
  EXPECT_GT(std::abs(TurnInTheOffice(o, 1.0, 15, 0.0, kFacingTheCorridorWall).heading_error_rad),
            0.04);
  o.skip_frames_facing_obstacle = true;  // the default
  EXPECT_LT(std::abs(TurnInTheOffice(o, 1.0, 15, 0.0, kFacingTheCorridorWall).heading_error_rad),
            0.02);
}

// Occupied cells of the live map where a person stepped onto floor the camera had seen free
// (at person_x, in front of the robot at x = 3 m in the office corridor), and of the
// corridor's walls, after the person was seen and then `wait_s` passed without a frame.
struct PersonAndWallCells {
  int person = 0;
  int walls = 0;
};
PersonAndWallCells MapAfterAPersonStepsIn(const NavigatorOptions& o, double wait_s,
                                          double person_x = 5.0) {
  sim::SimulatorOptions so;
  so.odometry = {};
  sim::World empty = sim::MakeOfficeWorld();
  empty.people.clear();
  empty.start = {3.0, 7.5, 0.0};
  sim::World with_person = empty;
  sim::Person person;
  person.waypoints = {{person_x, 7.5}};  // standing still
  with_person.people = {person};
  sim::Simulator before(empty, so), after(with_person, so);
  Navigator nav(sim::TrueFloorCamera(so.camera), o, before.SonarLayout());
  nav.Update({before.Now(), *before.ReadOdometry(), std::nullopt, std::nullopt});
  nav.SetPose(before.TruePose());
  for (int i = 0; i < 20; ++i) {
    sim::Simulator& sim = i < 12 ? before : after;  // the floor first, then the person on it
    nav.Update({sim.Now(), *sim.ReadOdometry(), std::nullopt, *sim.Capture()});
    before.Step(FromSeconds(0.2));
    after.Step(FromSeconds(0.2));
  }
  for (double t = 0; t < wait_s; t += 0.2) {
    nav.Update({before.Now(), *before.ReadOdometry(), std::nullopt, std::nullopt});
    before.Step(FromSeconds(0.2));
  }
  PersonAndWallCells cells;
  const mapping::OccupancyGrid map = nav.Map().ToOccupancyGrid();
  const mapping::GridGeometry& g = map.geometry();
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      if (map.at(x, y) != mapping::CellState::kOccupied) continue;
      const Point2 p = g.CellCenter({x, y});
      if (Distance(p, {person_x, 7.5}) < 0.4) ++cells.person;
      if (p.y < 6.6 || p.y > 8.4) ++cells.walls;
    }
  return cells;
}

TEST(NavigatorTest, APersonOnFloorSeenFreeLeavesTheMapOnceOutOfViewTheWallsStay) {
  NavigatorOptions o = TestOptions();
  o.tracking.enabled = false;  // the map from the true pose
  o.sonar_clearing = false;    // the camera's map alone
  const double hold_s = o.replanning.transient_obstacle_s;
  const PersonAndWallCells seen = MapAfterAPersonStepsIn(o, 0.0);
  EXPECT_GE(seen.person, 3);
  EXPECT_GE(seen.walls, 10);
  const PersonAndWallCells soon = MapAfterAPersonStepsIn(o, hold_s - 3.0);
  EXPECT_EQ(soon.person, seen.person);
  const PersonAndWallCells later = MapAfterAPersonStepsIn(o, hold_s + 2.0);
  EXPECT_EQ(later.person, 0);
  EXPECT_EQ(later.walls, seen.walls);
  // Within 1.5 m of the robot it stays.
  const PersonAndWallCells near = MapAfterAPersonStepsIn(o, 0.0, 4.2);
  EXPECT_GE(near.person, 3);
  EXPECT_EQ(MapAfterAPersonStepsIn(o, hold_s + 2.0, 4.2).person, near.person);
  o.replanning.transient_obstacle_s = 0.0;  // never
  EXPECT_EQ(MapAfterAPersonStepsIn(o, hold_s + 2.0).person, seen.person);
}

TEST(NavigatorTest, TheTrackerDoesNotMatchWhileTurningCloseToAWallWhenAsked) {
  NavigatorOptions o = TestOptions();
  o.skip_frames_facing_obstacle = false;  // the frames are integrated, but not matched
  o.tracking.min_front_clearance_m = 0.6;
  const TurnResult gated = TurnInTheOffice(o, 1.0, 15, 0.0, kFacingTheCorridorWall);
  EXPECT_LT(std::abs(gated.heading_error_rad), 0.02);
  EXPECT_GT(gated.timings.track_matches, 0);  // the frames facing away from the wall
  EXPECT_LT(gated.timings.track_matches, 15);
  o.tracking.min_front_clearance_m = 0.0;  // the default: match every frame
  EXPECT_GT(std::abs(TurnInTheOffice(o, 1.0, 15, 0.0, kFacingTheCorridorWall).heading_error_rad),
            0.04);
}

TEST(NavigatorTest, WallHeadingCorrectsWhenEnabledAndOnlyThen) {
  NavigatorOptions o = TestOptions();
  o.tracking.enabled = false;
  ASSERT_TRUE(o.wall_heading.enabled);  // the default
  EXPECT_GT(TurnInTheOffice(o, 0.3, 30).timings.wall_heading_corrections, 0);
  // Not with a reference map (the kidnapped phase) unless asked.
  EXPECT_EQ(TurnInTheOffice(o, 0.3, 30, 0.0, std::nullopt, true).timings.wall_heading_corrections,
            0);
  o.wall_heading.with_reference_map = true;
  EXPECT_GT(TurnInTheOffice(o, 0.3, 30, 0.0, std::nullopt, true).timings.wall_heading_corrections,
            0);
  o.wall_heading.enabled = false;
  EXPECT_EQ(TurnInTheOffice(o, 0.3, 30).timings.wall_heading_corrections, 0);
}

TEST(NavigatorTest, FloorOdometryKeepsTheHeadingThroughTurns) {
  NavigatorOptions o = TestOptions();
  o.tracking.enabled = false;
  o.floor_odometry.enabled = false;
  // 30 frames at 0.6 rad/s in the south-west room with a 5% wheel-base error: 3.6 rad of
  // turning, 0.18 rad of it wrong in the odometry.
  const TurnResult off = TurnInTheOffice(o, 0.6, 30, 0.05, Pose2{4.0, 3.5, 0.3});
  EXPECT_GT(std::abs(off.heading_error_rad), 0.1);
  EXPECT_EQ(off.timings.floor_odometry_accepted, 0);
  o.floor_odometry.enabled = true;  // the default
  const TurnResult on = TurnInTheOffice(o, 0.6, 30, 0.05, Pose2{4.0, 3.5, 0.3});
  EXPECT_LT(std::abs(on.heading_error_rad), 0.02);
  EXPECT_GE(on.timings.floor_odometry_accepted, 25);
}

TEST(NavigatorOptionsTest, DefaultsValidateAndBadValuesAreRejected) {
  NavigatorOptions o;
  EXPECT_TRUE(Validate(o).has_value());
  o.explore.strategy = "random";
  auto bad = Validate(o);
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("explore"), std::string::npos);
  o = NavigatorOptions{};
  o.unknown_cost = 0.5;
  auto cheap = Validate(o);
  ASSERT_FALSE(cheap.has_value());
  EXPECT_NE(cheap.error().message.find("unknown_cost"), std::string::npos);
  o = NavigatorOptions{};
  o.sonar_clearing_gap_m = -0.1;
  auto gap = Validate(o);
  ASSERT_FALSE(gap.has_value());
  EXPECT_NE(gap.error().message.find("sonar_clearing_gap_m"), std::string::npos);
  o = NavigatorOptions{};
  o.replanning.forget = "everything";
  auto forget = Validate(o);
  ASSERT_FALSE(forget.has_value());
  EXPECT_NE(forget.error().message.find("forget must be barrier or all"), std::string::npos);
  o = NavigatorOptions{};
  o.tracking.wide_search_scale = 0.5;
  auto wide = Validate(o);
  ASSERT_FALSE(wide.has_value());
  EXPECT_NE(wide.error().message.find("wide_search_scale"), std::string::npos);
  o = NavigatorOptions{};
  o.tracking.large_correction_frames = -1;
  EXPECT_FALSE(Validate(o).has_value());
  o = NavigatorOptions{};
  o.safety.give_way_s = std::nan("");
  auto give_way = Validate(o);
  ASSERT_FALSE(give_way.has_value());
  EXPECT_NE(give_way.error().message.find("give_way_s"), std::string::npos);
  o = NavigatorOptions{};
  o.safety.mover_shift_m = 0.0;
  EXPECT_FALSE(Validate(o).has_value());
}

}  // namespace
}  // namespace floornav::nav
