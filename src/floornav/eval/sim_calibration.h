// The paper's calibration procedure performed in the simulator, as a
// user would with a real robot. A white square is placed on the floor in front of the robot;
// the robot drives (with its noisy odometry) to several poses, backing up and turning; at each
// it renders a frame, detects the square and records the odometry. Phase 1 runs on all frames,
// phase 2 on the frames plus odometry. The result is compared with the simulator's exact
// camera (TrueFloorCamera), which a real robot cannot do.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "floornav/camera/calibration.h"
#include "floornav/camera/camera_file.h"
#include "floornav/camera/options.h"
#include "floornav/core/error.h"
#include "floornav/eval/calibration_check.h"
#include "floornav/sim/simulator.h"
#include "floornav/sim/world.h"

namespace floornav::eval {

struct SimCalibrationOptions {
  double square_side_m = 0.21;
  // Square centre ahead of the robot at the start (m); moved further when the first view
  // cannot see it whole, as a user would.
  double square_distance_m = 1.1;
  // View poses relative to the start: robot x (backing up is negative) and yaw (rad).
  std::vector<double> backups_m = {0.0, -0.2, -0.4};
  std::vector<double> yaws_rad = {0.0, 0.14, -0.14};
  std::string date;  // written into the camera file
};

struct SimCalibrationResult {
  camera::CameraFile file;
  camera::Phase1Result phase1;
  camera::Phase2Result phase2;
  std::vector<cv::Mat> images;
  std::vector<Pose2> odometry;
  std::vector<std::vector<Point2>> detections;
  TruthCheck truth;
};

// Runs the whole procedure. The world is copied and the square added to it.
Expected<SimCalibrationResult> CalibrateInSimulator(sim::World world,
                                                    const sim::SimulatorOptions& sim_options,
                                                    const camera::CameraOptions& camera_options,
                                                    const SimCalibrationOptions& options);

}  // namespace floornav::eval
