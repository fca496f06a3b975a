// The real robot's companion file of trajectory.csv: raw odometry and sonar per cycle.
#include "floornav/app/mission_files.h"

#include <gtest/gtest.h>

namespace floornav::app {
namespace {

TEST(RobotSensorsCsvTest, OneLinePerCycleWithOdometryLinkAndEverySonar) {
  eval::RobotSensorRow up;
  up.time_s = 0.1;
  up.odometry.T_odom_base = {1.0, -0.5, 0.25};
  up.odometry.linear_mps = 0.3;
  up.sonar_m = {0.5, 5.0, 1.25};
  eval::RobotSensorRow down;
  down.time_s = 0.2;
  down.link_up = false;
  down.odometry = up.odometry;
  EXPECT_EQ(RobotSensorsCsv({up, down}),
            "time_s,link_up,odom_x,odom_y,odom_yaw,odom_linear_mps,odom_angular_radps,sonar_0,"
            "sonar_1,sonar_2\n"
            "0.10,1,1.0000,-0.5000,0.2500,0.300,0.000,0.500,5.000,1.250\n"
            "0.20,0,1.0000,-0.5000,0.2500,0.300,0.000,,,\n");
}

}  // namespace
}  // namespace floornav::app
