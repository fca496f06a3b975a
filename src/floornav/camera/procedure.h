// The calibration procedure's steps between images and camera files, shared by the CLI
// (`floornav calibrate floor|robot`) and the simulated procedure (`floornav calibrate sim`).
// No I/O here: callers read the images and write the files.
#pragma once

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "floornav/camera/calibration.h"
#include "floornav/camera/camera_file.h"
#include "floornav/camera/square_detector.h"
#include "floornav/camera/target.h"

namespace floornav::camera {

// The target's points in one image, in ModelPoints order, as detected (raw pixels).
Expected<std::vector<Point2>> DetectTarget(const cv::Mat& image, const TargetDescription& target,
                                           const SquareDetectorOptions& options = {});

// The detected target drawn on a copy of the image (numbered square vertices, or board
// corners with corner 0 in red), for --save-detections and the docs.
cv::Mat DrawTarget(const cv::Mat& image, const TargetDescription& target,
                   const std::vector<Point2>& points);

// Pixels through the lens model (identity without one).
std::vector<Point2> UndistortPoints(const std::optional<LensModel>& lens,
                                    const std::vector<Point2>& pixels);

// A floor file (phase 1 only) from a phase 1 result.
Expected<CameraFile> MakeFloorFile(int width_px, int height_px, const TargetDescription& target,
                                   const Phase1Result& phase1, const std::optional<LensModel>& lens,
                                   std::string date);

// Phase 2 input from detections: each view's raw pixels mapped to F with the floor file.
Expected<std::vector<RobotView>> MakeRobotViews(const FloorCamera& floor,
                                                const std::vector<Pose2>& odometry,
                                                const std::vector<std::vector<Point2>>& pixels);

// The floor file completed with phase 2.
CameraFile WithRobotCalibration(CameraFile floor_file, const Phase2Result& phase2, int views,
                                std::string date);

// Reports for `--json` and for people: the fitted parameters and the residuals.
nlohmann::json Phase1Json(const Phase1Result& result);
nlohmann::json Phase2Json(const Phase2Result& result);
nlohmann::json CameraFileJson(const CameraFile& file);
std::string Phase1Text(const Phase1Result& result);
std::string Phase2Text(const Phase2Result& result);

// One row of a views file: the image and the robot's odometry pose when it was taken.
struct ViewRow {
  std::string image;
  Pose2 T_odom_base;
  int line = 0;
};

// Parses a views CSV: "image,x,y,yaw" per line (metres, radians), an optional header line,
// blank lines and '#' comments ignored. Errors (kParse) name the source and line.
Expected<std::vector<ViewRow>> ParseViewsCsv(std::string_view text, std::string_view source);

}  // namespace floornav::camera
