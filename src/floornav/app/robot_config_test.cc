// The `robot:` section of floornav's configuration: one robot model that the planner, the
// navigator, the sonar safety, the simulator and the pictures all take their robot from.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/core.hpp>

#include "floornav/app/config.h"
#include "floornav/core/testing/test_support.h"
#include "floornav/mapping/map_image.h"
#include "floornav/sim/world_image.h"

namespace floornav::app {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

Expected<FloornavConfig> Load(const std::vector<std::string>& sets) {
  return LoadFloornavConfig(std::nullopt, sets);
}

// The Pioneer driver's options are the `p2os` section: --set reaches them, they reach the run
// configuration the robot mission drives with, print-config lists them, and unknown keys fail.
TEST(RobotConfigTest, P2osSectionReachesTheDriverOptions) {
  auto c = Load({"p2os.write_deadline_s=0.12", "p2os.enable_gyro=true", "p2os.hold_after_s=0.4"});
  ASSERT_TRUE(c) << c.error().ToString();
  EXPECT_EQ(c->p2os.write_deadline_s, 0.12);
  EXPECT_TRUE(c->p2os.enable_gyro);
  EXPECT_EQ(c->p2os.hold_after_s, 0.4);
  const eval::RunConfig run = MakeRunConfig(*c);
  EXPECT_EQ(run.p2os.write_deadline_s, 0.12);
  EXPECT_TRUE(run.p2os.enable_gyro);
  EXPECT_THAT(DumpFloornavConfig(*c), HasSubstr("write_deadline_s: 0.12"));
  auto defaults = Load({});
  ASSERT_TRUE(defaults);
  EXPECT_EQ(defaults->p2os.write_deadline_s, robot::P2osOptions{}.write_deadline_s);
  EXPECT_FALSE(defaults->p2os.enable_gyro);
  auto unknown = Load({"p2os.no_such_key=1"});
  ASSERT_FALSE(unknown);
  EXPECT_THAT(unknown.error().ToString(), HasSubstr("no_such_key"));
}

TEST(RobotConfigTest, DefaultsKeepEveryModulesOwnValue) {
  auto c = Load({});
  ASSERT_TRUE(c) << c.error().ToString();
  // Derived exactly, so that the demo runs bit for bit as before the robot model.
  EXPECT_EQ(c->nav.robot_width_m, nav::NavigatorTuning{}.robot_width_m);
  EXPECT_EQ(c->planning.robot_width_m, 0.5);  // `floornav plan` now plans for the model's robot
  const nav::SafetyOptions safety;
  EXPECT_EQ(c->nav.safety.robot_front_m, safety.robot_front_m);
  EXPECT_EQ(c->nav.safety.robot_rear_m, safety.robot_rear_m);
  EXPECT_EQ(c->nav.safety.robot_half_width_m, safety.robot_half_width_m);
  const sim::DiffDriveOptions drive;
  EXPECT_EQ(c->sim.drive.wheel_base_m, drive.wheel_base_m);
  EXPECT_EQ(c->sim.drive.wheel_radius_m, drive.wheel_radius_m);
  EXPECT_EQ(c->sim.drive.footprint_front_m, drive.footprint_front_m);
  EXPECT_EQ(c->sim.drive.footprint_rear_m, drive.footprint_rear_m);
  EXPECT_EQ(c->sim.drive.footprint_half_width_m, drive.footprint_half_width_m);
  EXPECT_EQ(c->sim.drive.body_height_m, drive.body_height_m);
  const sim::SonarOptions sonar;
  EXPECT_EQ(c->sim.sonar.poses, sonar.poses);
  EXPECT_EQ(c->sim.sonar.beam_width_rad, sonar.beam_width_rad);
  EXPECT_EQ(c->sim.sonar.min_range_m, sonar.min_range_m);
  EXPECT_EQ(c->sim.sonar.max_range_m, sonar.max_range_m);
  const mapping::SonarVoteOptions votes;
  EXPECT_EQ(c->mapping.sonar.beam_width_rad, votes.beam_width_rad);
  EXPECT_EQ(c->mapping.sonar.min_range_m, votes.min_range_m);
  EXPECT_EQ(c->mapping.sonar.max_range_m, votes.max_range_m);
  EXPECT_EQ(c->sim.camera.mount.height_m, sim::SimCameraOptions{}.mount.height_m);
  EXPECT_EQ(c->sim.camera.mount.pitch_rad, sim::SimCameraOptions{}.mount.pitch_rad);
}

// One key of the robot section reaches every module that has the robot in it.
TEST(RobotConfigTest, ARobotKeyChangesEveryConsumer) {
  auto c = Load({"robot.footprint.half_width_m=0.25", "robot.footprint.front_m=0.3",
                 "robot.wheel_base_m=0.4", "robot.camera_mount.height_m=0.7",
                 "robot.sonar.max_range_m=4"});
  ASSERT_TRUE(c) << c.error().ToString();
  const double width = 0.5 + 0.12;  // the body plus robot.planning_clearance_m
  // The planner (`floornav plan`) and the navigator's planner.
  EXPECT_DOUBLE_EQ(c->planning.robot_width_m, width);
  const nav::NavigatorOptions nav =
      nav::MakeNavigatorOptions(c->nav, c->vision, c->mapping, c->planning, c->localization);
  EXPECT_DOUBLE_EQ(nav.robot_width_m, width);
  EXPECT_DOUBLE_EQ(nav.planning.robot_width_m, width);
  // The sonar safety and the sonar votes.
  EXPECT_EQ(nav.safety.robot_half_width_m, 0.25);
  EXPECT_EQ(nav.safety.robot_front_m, 0.3);
  EXPECT_EQ(nav.mapping.sonar.max_range_m, 4.0);
  // The simulator: body, wheels, sonar and camera.
  const sim::Simulator simulator(sim::MakeOfficeWorld(), c->sim);
  EXPECT_EQ(simulator.options().drive.footprint_half_width_m, 0.25);
  EXPECT_EQ(simulator.options().drive.footprint_front_m, 0.3);
  EXPECT_EQ(simulator.options().drive.wheel_base_m, 0.4);
  EXPECT_EQ(simulator.options().sonar.max_range_m, 4.0);
  EXPECT_EQ(simulator.options().camera.mount.height_m, 0.7);
  // The pictures: the world picture's footprint and the map pictures' disc.
  sim::WorldImageOptions wide, standard;
  wide.footprint = c->robot.footprint;
  const sim::World world = sim::MakeOfficeWorld();
  const cv::Mat a = sim::DrawWorld(world, wide), b = sim::DrawWorld(world, standard);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GT(cv::norm(a, b, cv::NORM_L1), 0.0);
  EXPECT_DOUBLE_EQ(robot::BoundingRadiusM(c->robot.footprint), std::hypot(0.3, 0.25));
}

TEST(RobotConfigTest, ADerivedKeyIsAnErrorNamingItsSource) {
  for (const std::string set :
       {"nav.robot_width_m=0.6", "planning.robot_width_m=0.6", "sim.drive.wheel_base_m=0.4",
        "nav.safety.robot_half_width_m=0.2", "sim.camera.mount.height_m=0.7"}) {
    auto c = Load({set});
    ASSERT_FALSE(c) << set;
    EXPECT_EQ(c.error().code, ErrorCode::kConfig);
    EXPECT_THAT(c.error().message, HasSubstr("robot model")) << set;
    EXPECT_THAT(c.error().message, HasSubstr(set.substr(0, set.find('.')))) << set;
  }
  auto c = Load({"nav.robot_width_m=0.6"});
  EXPECT_THAT(c.error().message, HasSubstr("robot.planning_clearance_m"));
}

TEST(RobotConfigTest, AVisionKeyTheProfileFixesIsAnError) {
  auto fixed = Load({"vision.downsample=1"});
  ASSERT_FALSE(fixed);
  EXPECT_THAT(fixed.error().message, HasSubstr("vision.downsample is fixed by vision.profile"));
  auto paper = Load({"vision.profile=paper", "vision.colour_model=true"});
  ASSERT_FALSE(paper);
  EXPECT_THAT(paper.error().message, HasSubstr("'paper'"));
  auto custom = Load({"vision.profile=custom", "vision.downsample=1"});
  EXPECT_TRUE(custom) << custom.error().ToString();
  EXPECT_TRUE(Load({"vision.window_px=9"}));  // numeric parameters apply to every profile
}

TEST(RobotConfigTest, InvalidRobotNamesTheField) {
  auto c = Load({"robot.footprint.half_width_m=-1"});
  ASSERT_FALSE(c);
  EXPECT_THAT(c.error().message, HasSubstr("robot"));
  EXPECT_THAT(c.error().message, HasSubstr("half_width_m"));
  auto sonar = Load({"robot.sonar.max_range_m=0.05"});
  ASSERT_FALSE(sonar);
  EXPECT_THAT(sonar.error().message, HasSubstr("robot.sonar"));
  EXPECT_THAT(sonar.error().message, HasSubstr("max_range_m must be > min_range_m"));
  auto unknown = Load({"robot.wheelbase_m=0.3"});
  ASSERT_FALSE(unknown);
  EXPECT_THAT(unknown.error().message, HasSubstr("unknown key 'robot.wheelbase_m'"));
}

TEST(RobotConfigTest, PrintedConfigUsesShortestNumbersAndLoadsBackExactly) {
  auto c = Load({"robot.footprint.rear_m=0.3", "nav.safety.stop_distance_m=0.1"});
  ASSERT_TRUE(c) << c.error().ToString();
  const std::string text = DumpFloornavConfig(*c);
  EXPECT_THAT(text, HasSubstr("resolution_m: 0.05\n"));
  EXPECT_THAT(text, HasSubstr("rear_m: 0.3\n"));
  EXPECT_THAT(text, HasSubstr("stop_distance_m: 0.1\n"));
  EXPECT_THAT(text, Not(HasSubstr("0000000")));
  EXPECT_THAT(text, Not(HasSubstr("robot_width_m")));
  EXPECT_THAT(text, Not(HasSubstr("footprint_half_width_m")));
  floornav::testing::TempDir dir;
  std::ofstream(dir.File("printed.yaml")) << text;
  auto again = LoadFloornavConfig(dir.File("printed.yaml"), {});
  ASSERT_TRUE(again) << again.error().ToString();
  EXPECT_EQ(DumpFloornavConfig(*again), text);
  // Every field, derived ones included, reads back to the same bits.
  EXPECT_EQ(config::DumpYaml(*again), config::DumpYaml(*c));
  EXPECT_EQ(again->nav.safety.stop_distance_m, 0.1);
  EXPECT_EQ(again->mapping.grid.resolution_m, 0.05);
  EXPECT_EQ(again->nav.floor_odometry.max_yaw_sigma_rad, c->nav.floor_odometry.max_yaw_sigma_rad);
}

TEST(RobotConfigTest, ShortestNumbersReadBackToTheSameValue) {
  for (double v :
       {0.05, 0.1 + 0.2, 1.0 / 3.0, 1e-5, 1e-7, 5e-5, 2.5e-4, 6.2832, 1e300, -0.0, 3.0}) {
    const std::string s = config::ShortestNumber(v);
    auto node = config::ParseYaml(s, "test");
    ASSERT_TRUE(node);
    EXPECT_EQ(node->as<double>(), v) << s;
  }
  EXPECT_EQ(config::ShortestNumber(0.05), "0.05");
  EXPECT_EQ(config::ShortestNumber(3.0), "3");
  EXPECT_EQ(config::ShortestNumber(0.0001), "0.0001");
  EXPECT_EQ(config::ShortestNumber(2.5e-4), "0.00025");
  EXPECT_EQ(config::ShortestNumber(1e-5), "1e-05");
  EXPECT_EQ(config::ShortestNumber(1e300), "1e+300");
  EXPECT_EQ(config::ShortestNumber(0.1f), "0.1");
}

}  // namespace
}  // namespace floornav::app
