// The modules' options an evaluation run uses. The app's FloornavConfig holds them as its
// sections; eval takes them in this form so that it depends on the modules, not on the app.
#pragma once

#include <cstdint>

#include "floornav/camera/options.h"
#include "floornav/nav/navigator_options.h"
#include "floornav/robot/p2os_robot.h"
#include "floornav/robot/robot_model.h"
#include "floornav/sim/simulator.h"

namespace floornav::eval {

struct RunConfig {
  std::uint64_t random_seed = 1;  // mixed into the mission's random draws
  nav::NavigatorOptions nav;      // nav::MakeNavigatorOptions of the config's sections
  sim::SimulatorOptions sim;
  camera::CameraOptions camera;
  robot::RobotModel robot;  // the model the sections above were derived from (ApplyRobotModel)
  robot::P2osOptions p2os;  // the real robot's driver (RunRobotMission)
};

}  // namespace floornav::eval
