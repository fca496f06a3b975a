// The output files of `floornav mission` and `floornav acceptance`: maps (ROS map and picture),
// trajectories (CSV) and reports (JSON), written from what the eval runners return.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/eval/acceptance.h"
#include "floornav/eval/mission.h"
#include "floornav/eval/rig.h"
#include "floornav/eval/robot_mission.h"

namespace floornav::app {

// The map with the true trajectory, the estimated one (broken where the robot was kidnapped),
// the planned paths (earlier ones lighter), the goals, the robot and `people`'s loops (teal).
cv::Mat DrawMissionMap(const eval::RunPicture& picture,
                       const std::vector<std::vector<Point2>>& people = {});

// An exploration's coverage of the reachable floor against simulated time (coverage.png).
cv::Mat DrawCoverageCurve(const eval::ExplorationReport& exploration);

// One line per cycle (docs/mission.md, trajectory.csv).
std::string TrajectoryCsv(const std::vector<eval::TrajectoryRow>& rows);

// A real robot's raw readings, one line per cycle (robot_sensors.csv): the driver's odometry
// and speeds, whether the link was up, and the sonar ranges (sonar_0 .. sonar_N-1, metres).
std::string RobotSensorsCsv(const std::vector<eval::RobotSensorRow>& rows);

// DIR/map.yaml + map.pgm, map.png, trajectory.csv and report.json (and, for an exploration,
// coverage.png); kIo on failure.
Expected<void> WriteMissionFiles(const std::string& dir, const eval::MissionRun& run);

// The same files for a real robot's run (estimated poses only), and robot_sensors.csv.
Expected<void> WriteRobotMissionFiles(const std::string& dir, const eval::RobotMissionRun& run);

// Writers into DIR (which must exist): missed-WORLD-goalN.png per missed goal, and per world
// map-WORLD.png and trajectory-WORLD.csv (every goal's true and estimated poses).
eval::AcceptanceOutputs AcceptanceFiles(const std::string& dir);

}  // namespace floornav::app
