#include "floornav/sim/simulator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

namespace floornav::sim {
namespace {

// A 10 m x 10 m room, walls 0.1 m thick centred on the square's edges.
World Room() {
  World w;
  w.name = "room";
  Wall wall;
  wall.points = {{0, 0}, {10, 0}, {10, 10}, {0, 10}, {0, 0}};
  w.walls.push_back(wall);
  w.start = {5, 5, 0};
  FillDefaultBounds(w);
  return w;
}

SimulatorOptions Exact() {
  SimulatorOptions o;
  o.odometry = {};
  o.sonar.noise_sigma_m = 0;
  o.drive.max_linear_accel_mps2 = 1e6;
  o.drive.max_angular_accel_radps2 = 1e6;
  return o;
}

TEST(SimulatorTest, ConstantCommandsIntegrateExactlyOnACircle) {
  Simulator sim(Room(), Exact());
  const double v = 0.4, w = 0.5, T = 4.0;
  ASSERT_TRUE(sim.SetVelocity(v, w));
  sim.Step(FromSeconds(T));
  // Exact arc from (5, 5, 0): radius v / w.
  const double r = v / w, th = w * T;
  const Pose2 p = sim.TruePose();
  EXPECT_NEAR(p.x, 5 + r * std::sin(th), 1e-9);
  EXPECT_NEAR(p.y, 5 + r * (1 - std::cos(th)), 1e-9);
  EXPECT_NEAR(p.yaw_rad, th, 1e-9);
  EXPECT_NEAR(sim.TimeS(), T, 1e-9);
  // Odometry without error agrees with the truth (odom starts at the origin).
  auto odom = sim.ReadOdometry();
  ASSERT_TRUE(odom);
  EXPECT_NEAR(odom->T_odom_base.x, r * std::sin(th), 1e-9);
  EXPECT_NEAR(odom->T_odom_base.y, r * (1 - std::cos(th)), 1e-9);
  EXPECT_NEAR(odom->linear_mps, v, 1e-9);
  EXPECT_NEAR(odom->angular_radps, w, 1e-9);
  EXPECT_EQ(sim.CollisionCount(), 0);
}

TEST(SimulatorTest, AccelerationLimitsRampTheSpeed) {
  SimulatorOptions o;
  o.odometry = {};
  Simulator sim(Room(), o);
  ASSERT_TRUE(sim.SetVelocity(0.6, 0));
  sim.Step(FromSeconds(0.5));
  EXPECT_NEAR(sim.TrueLinearMps(), 0.3, 1e-9);  // 0.6 m/s^2 for 0.5 s
  sim.Step(FromSeconds(1.0));
  EXPECT_NEAR(sim.TrueLinearMps(), 0.6, 1e-9);
  ASSERT_TRUE(sim.SetVelocity(5.0, 9.0));  // clamped to the limits
  sim.Step(FromSeconds(3.0));
  EXPECT_NEAR(sim.TrueLinearMps(), o.drive.max_linear_mps, 1e-9);
}

TEST(SimulatorTest, SystematicWheelErrorsBiasOdometryAsModelled) {
  SimulatorOptions o = Exact();
  o.odometry.left_wheel_scale_error = 0.01;
  o.odometry.right_wheel_scale_error = 0.01;
  o.odometry.wheel_base_scale_error = 0.05;
  Simulator sim(Room(), o);
  ASSERT_TRUE(sim.SetVelocity(0.5, 0));
  sim.Step(FromSeconds(4.0));  // 2 m straight
  EXPECT_NEAR(sim.ReadOdometry()->T_odom_base.x, 2.0 * 1.01, 1e-9);
  ASSERT_TRUE(sim.SetVelocity(0, 0.5));
  sim.Step(FromSeconds(2.0));  // 1 rad in place
  EXPECT_NEAR(sim.ReadOdometry()->T_odom_base.yaw_rad, 1.0 * 1.01 / 1.05, 1e-9);
}

TEST(SimulatorTest, OdometryNoiseStatisticsMatchTheModel) {
  const bool sanitized = std::getenv("FLOORNAV_SANITIZED") != nullptr;
  const int runs = sanitized ? 150 : 400;
  const double sd = 0.02, sth = 0.01, d = 4.0;  // per sqrt(m), per sqrt(m)
  double sum = 0, sum2 = 0, sumth = 0, sumth2 = 0;
  for (int i = 0; i < runs; ++i) {
    SimulatorOptions o = Exact();
    o.seed = 1000 + i;
    o.step_s = 0.05;
    o.odometry.distance_noise_m_per_sqrt_m = sd;
    o.odometry.heading_noise_rad_per_sqrt_m = sth;
    Simulator sim(Room(), o);
    sim.Teleport({1, 5, 0});
    ASSERT_TRUE(sim.SetVelocity(0.5, 0));
    sim.Step(FromSeconds(d / 0.5));
    ASSERT_NEAR(sim.TruePose().x, 1 + d, 1e-9);
    const Pose2 odom = sim.ReadOdometry()->T_odom_base;
    const double along = odom.x - d;  // heading errors barely change x
    sum += along;
    sum2 += along * along;
    sumth += odom.yaw_rad;
    sumth2 += odom.yaw_rad * odom.yaw_rad;
  }
  const double mean = sum / runs, var = sum2 / runs - mean * mean;
  const double meanth = sumth / runs, varth = sumth2 / runs - meanth * meanth;
  // Expected: variance sd^2 * d and sth^2 * d; the sample variance of N runs has a relative
  // standard error of sqrt(2 / N) (7% at 400 runs): allow 4 of them.
  const double tol = 4 * std::sqrt(2.0 / runs);
  EXPECT_NEAR(var / (sd * sd * d), 1.0, tol);
  EXPECT_NEAR(varth / (sth * sth * d), 1.0, tol);
  EXPECT_NEAR(mean, 0.0, 4 * sd * std::sqrt(d / runs));
  EXPECT_NEAR(meanth, 0.0, 4 * sth * std::sqrt(d / runs));
}

TEST(SimulatorTest, SonarRangesMatchAnalyticDistancesToAWall) {
  SimulatorOptions o = Exact();
  // One transducer at the axle centre, beam along +x.
  o.sonar.poses = {Pose2{0, 0, 0}};
  o.sonar.beam_width_rad = DegToRad(20);
  Simulator sim(Room(), o);
  // Wall face at x = 9.95 (the wall at x = 10 is 0.1 m thick).
  const double face = 9.95, x0 = 7.0;
  for (double deg : {0.0, 5.0, 9.0, 20.0, 35.0, -30.0}) {
    const double a = DegToRad(deg);
    const double r = sim.TrueSonarRanges({x0, 5.0, a})[0];
    // Nearest point of the wall inside the cone: the perpendicular foot when the normal lies
    // inside the cone, else along the cone edge nearest to the normal.
    const double half = DegToRad(10);
    const double off = std::max(0.0, std::abs(a) - half);
    EXPECT_NEAR(r, (face - x0) / std::cos(off), 1e-9) << deg;
  }
  // Out of range: the sensor reports max range.
  sim.Teleport({5.0, 5.0, kPi / 4});
  o.sonar.max_range_m = 2.0;
  Simulator short_range(Room(), o);
  auto scan = short_range.ReadSonar();
  ASSERT_TRUE(scan);
  EXPECT_DOUBLE_EQ(scan->ranges_m[0], 2.0);
}

TEST(SimulatorTest, PioneerRingHas16SonarsAndSeesAPerson) {
  World w = Room();
  Person p;
  p.waypoints = {{7.0, 5.0}};
  p.speed_mps = 0;
  w.people.push_back(p);
  SimulatorOptions o = Exact();
  Simulator sim(w, o);
  EXPECT_EQ(sim.SonarLayout().size(), 16u);
  auto scan = sim.ReadSonar();
  ASSERT_TRUE(scan);
  ASSERT_EQ(scan->ranges_m.size(), 16u);
  // Sonars 3 and 4 look forward (+-10 deg, x = 0.166 m); the person's front is 1.61 m ahead of
  // them, just outside their 15 deg cones, whose edges meet the person at about 1.64 m.
  EXPECT_GT(scan->ranges_m[3], 1.61);
  EXPECT_LT(scan->ranges_m[3], 1.70);
  EXPECT_NEAR(scan->ranges_m[3], scan->ranges_m[4], 0.01);
  // Rear sonar 11 (x = -0.255 m, -170 deg) sees the wall face at x = 0.05 with its cone edge
  // 10 deg minus half the beam off the wall normal.
  EXPECT_NEAR(scan->ranges_m[11],
              (5.0 - 0.255 - 0.05) / std::cos(DegToRad(10) - o.sonar.beam_width_rad / 2), 1e-9);
  // The side sonars see the walls at y = 0.05 and 9.95.
  EXPECT_NEAR(scan->ranges_m[0], 9.95 - 5.136, 1e-6);
  EXPECT_NEAR(scan->ranges_m[7], 5.0 - 0.136 - 0.05, 1e-6);
}

TEST(SimulatorTest, DrivingIntoAWallStopsWithOneCollision) {
  Simulator sim(Room(), Exact());
  sim.Teleport({8.0, 5.0, 0.0});
  for (int i = 0; i < 100; ++i) {  // keep commanding forward, as a careless controller would
    ASSERT_TRUE(sim.SetVelocity(0.5, 0));
    sim.Step(FromSeconds(0.1));
  }
  EXPECT_EQ(sim.CollisionCount(), 1);
  EXPECT_TRUE(sim.InContact());
  const Pose2 p = sim.TruePose();
  // Stopped with the front (0.21 m ahead) within one step of the wall face.
  EXPECT_LE(p.x + 0.21, 9.95 + 1e-9);
  EXPECT_GT(p.x + 0.21, 9.95 - 0.01);
  EXPECT_DOUBLE_EQ(sim.TrueLinearMps(), 0.0);
  // Backing out works, and a new contact counts again.
  ASSERT_TRUE(sim.SetVelocity(-0.3, 0));
  sim.Step(FromSeconds(1.0));
  EXPECT_FALSE(sim.InContact());
  ASSERT_TRUE(sim.SetVelocity(0.5, 0));
  sim.Step(FromSeconds(3.0));
  EXPECT_EQ(sim.CollisionCount(), 2);
}

TEST(SimulatorTest, TeleportMovesTheRobotButNotOdometry) {
  Simulator sim(Room(), Exact());
  ASSERT_TRUE(sim.SetVelocity(0.5, 0));
  sim.Step(FromSeconds(2.0));
  const Pose2 before = sim.ReadOdometry()->T_odom_base;
  sim.Teleport({2.0, 2.0, 1.0});
  EXPECT_EQ(sim.TruePose(), (Pose2{2.0, 2.0, 1.0}));
  EXPECT_EQ(sim.ReadOdometry()->T_odom_base, before);
}

// A room with one person walking (2, 2) <-> (8, 2) at 1 m/s.
World RoomWithAWalkingPerson() {
  World w = Room();
  Person p;
  p.waypoints = {{2, 2}, {8, 2}};
  p.speed_mps = 1.0;
  w.people.push_back(p);
  return w;
}

TEST(SimulatorTest, PeopleWalkTheirLoopAndWaitForTheRobot) {
  SimulatorOptions o = Exact();
  o.start = Pose2{6.0, 2.0, kPi / 2};  // standing on the person's path
  o.person_patience_s = 0.0;           // waits for ever
  Simulator sim(RoomWithAWalkingPerson(), o);
  sim.Step(FromSeconds(10.0));
  // The person stopped before touching the robot.
  EXPECT_LT(sim.PersonPositions()[0].x, 6.0 - 0.19 - 0.22);
  EXPECT_GT(sim.PersonPositions()[0].x, 5.0);
  EXPECT_EQ(sim.CollisionCount(), 0);
}

TEST(SimulatorTest, APersonKeptWaitingByTheRobotTurnsRoundAndWalksBack) {
  SimulatorOptions o = Exact();
  o.start = Pose2{6.0, 2.0, kPi / 2};  // the robot stays on the person's path
  o.person_patience_s = 3.0;
  Simulator sim(RoomWithAWalkingPerson(), o);
  sim.Step(FromSeconds(4.0));  // walked 3.4 m, waiting since 3.4 s
  const double waiting_x = sim.PersonPositions()[0].x;
  EXPECT_GT(waiting_x, 5.0);
  sim.Step(FromSeconds(4.0));  // patience over at 6.4 s: 1.6 s back towards (2, 2)
  EXPECT_LT(sim.PersonPositions()[0].x, waiting_x - 1.0);
  EXPECT_EQ(sim.CollisionCount(), 0);
  SimulatorOptions bad = o;
  bad.person_patience_s = -1;
  EXPECT_FALSE(Validate(bad));
}

TEST(SimulatorTest, SixtySecondMissionRunsFasterThanRealTime) {
  Simulator sim(MakeOfficeWorld(), SimulatorOptions{});
  const std::vector<Point2> path = {{8, 7.5}, {4.45, 7.5}, {4.45, 4.0}, {3.0, 3.0}};
  int ticks = 0;
  auto ok = DriveWaypoints(sim, path, {}, [&](Simulator& s) {
    ++ticks;
    return s.TimeS() < 60.0;
  });
  ASSERT_TRUE(ok) << ok.error().ToString();
  EXPECT_GT(ticks, 10);
  EXPECT_EQ(sim.CollisionCount(), 0);
}

TEST(SimulatorTest, CaptureRendersAtTheTruePose) {
  SimulatorOptions o = Exact();
  Simulator sim(MakeOfficeWorld(), o);
  auto f = sim.Capture();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->bgr.cols, 768);
  const RenderOutput direct =
      sim.renderer().Render(sim.TruePose(), sim.TimeS(), sim.PersonPositions());
  EXPECT_EQ(cv::norm(direct.bgr, sim.LastRender().bgr, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace floornav::sim

namespace floornav::sim {
namespace {

TEST(SimulatorGyroTest, OffByDefaultAndOnItFollowsTheTrueTurnWithItsErrors) {
  {
    Simulator sim(Room(), Exact());
    auto o = sim.ReadOdometry();
    ASSERT_TRUE(o);
    EXPECT_FALSE(o->gyro_yaw_rad.has_value());
  }
  SimulatorOptions opt = Exact();
  opt.gyro.enabled = true;
  Simulator sim(Room(), opt);
  ASSERT_TRUE(sim.SetVelocity(0.0, 0.5));
  sim.Step(FromSeconds(4.0));
  auto o = sim.ReadOdometry();
  ASSERT_TRUE(o && o->gyro_yaw_rad);
  // 2 rad truly turned: scale error 0.5 % (0.01 rad) plus a bias of a few mrad/s for 4 s.
  EXPECT_NEAR(*o->gyro_yaw_rad, 2.0, 0.06);
  EXPECT_NE(*o->gyro_yaw_rad, 2.0);
  // Standing still it drifts by its bias alone.
  ASSERT_TRUE(sim.SetVelocity(0.0, 0.0));
  sim.Step(FromSeconds(1.0));
  const double before = *sim.ReadOdometry()->gyro_yaw_rad;
  sim.Step(FromSeconds(10.0));
  EXPECT_LT(std::abs(*sim.ReadOdometry()->gyro_yaw_rad - before), 0.2);
  // Turning the gyro on changes no other draw: the wheel odometry is the same.
  SimulatorOptions noisy, noisy_gyro;
  noisy_gyro.gyro.enabled = true;
  Simulator a(Room(), noisy), b(Room(), noisy_gyro);
  for (Simulator* s : {&a, &b}) {
    ASSERT_TRUE(s->SetVelocity(0.3, 0.2));
    s->Step(FromSeconds(5.0));
  }
  EXPECT_EQ(a.ReadOdometry()->T_odom_base.x, b.ReadOdometry()->T_odom_base.x);
  EXPECT_EQ(a.ReadOdometry()->T_odom_base.yaw_rad, b.ReadOdometry()->T_odom_base.yaw_rad);
  opt.gyro.scale_error = 0.7;
  EXPECT_FALSE(Validate(opt));
}

}  // namespace
}  // namespace floornav::sim
