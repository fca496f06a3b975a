// The output files of `floornav mission` and `floornav acceptance`: maps (ROS map and picture),
// trajectories (CSV) and reports (JSON), written from what the eval runners return.
#pragma once

#include <condition_variable>
#include <mutex>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <thread>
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
// coverage.png); kIo on failure. The pictures first, then WriteMissionState's files.
Expected<void> WriteMissionFiles(const std::string& dir, const eval::MissionRun& run);

// What an autosave keeps (no pictures: they cost more than the rest together): DIR/map.yaml +
// map.pgm (one pair), trajectory.csv, then report.json, each replaced atomically, so a process
// killed at any instant leaves the files of one save or another, never a torn one. kIo on
// failure.
Expected<void> WriteMissionState(const std::string& dir, const eval::MissionRun& run);

// Writes a run's autosaves (WriteMissionState) on a thread of its own, so the run does not wait
// for the disk (every file is flushed to disk before its rename). A save handed over while the
// last one is still being written waits as the pending one; a newer one replaces it (only the
// newest state matters). A failed save is said once (a warning) and the next one is tried.
// Finish() (and the destructor) returns once the pending save is written: after it, nothing
// more is written into DIR, so the final files that follow are never overwritten by a save.
class AutosaveWriter {
 public:
  explicit AutosaveWriter(std::string dir);
  ~AutosaveWriter();
  AutosaveWriter(const AutosaveWriter&) = delete;
  AutosaveWriter& operator=(const AutosaveWriter&) = delete;

  void Save(eval::MissionRun so_far);
  void Finish();
  int saves_written() const;

 private:
  void Loop();

  const std::string dir_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<eval::MissionRun> pending_;
  bool finishing_ = false;
  bool warned_ = false;
  int written_ = 0;
  std::thread thread_;  // last: started once the members above exist
};

// The same files for a real robot's run (estimated poses only), and robot_sensors.csv.
Expected<void> WriteRobotMissionFiles(const std::string& dir, const eval::RobotMissionRun& run);

// Writers into DIR (which must exist): missed-WORLD-goalN.png per missed goal, and per world
// map-WORLD.png and trajectory-WORLD.csv (every goal's true and estimated poses).
eval::AcceptanceOutputs AcceptanceFiles(const std::string& dir);

}  // namespace floornav::app
