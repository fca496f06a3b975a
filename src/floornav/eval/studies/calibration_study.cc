#include "floornav/eval/studies/calibration_study.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/calib3d.hpp>

#include "floornav/camera/calibration.h"
#include "floornav/camera/target.h"
#include "floornav/core/image_io.h"

namespace floornav::eval::studies {
namespace {

namespace fs = std::filesystem;

struct BoardSet {
  const char* label;
  const char* folder;
  std::vector<const char*> prefixes;
  int cols, rows;
};

std::vector<fs::path> Photos(const fs::path& dir, const std::vector<const char*>& prefixes,
                             int max_images) {
  std::vector<fs::path> files;
  for (const char* prefix : prefixes) {
    std::vector<fs::path> set;
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      if (name.starts_with(prefix) && e.path().extension() == ".jpg") set.push_back(e.path());
    }
    std::sort(set.begin(), set.end());
    if (max_images > 0 && static_cast<int>(set.size()) > max_images) set.resize(max_images);
    files.insert(files.end(), set.begin(), set.end());
  }
  return files;
}

// OpenCV's homography from the model points to the detected corners (empty on failure).
Expected<Eigen::Matrix3d> OpenCvHomography(const std::vector<Point2>& model,
                                           const std::vector<Point2>& corners) {
  std::vector<cv::Point2f> m, px;
  for (const auto& p : model) m.emplace_back(p.x, p.y);
  for (const auto& p : corners) px.emplace_back(p.x, p.y);
  const cv::Mat H = cv::findHomography(m, px, 0);
  if (H.empty()) return MakeError(ErrorCode::kNotConverged, "findHomography failed");
  Eigen::Matrix3d out;
  for (int i = 0; i < 9; ++i) out(i / 3, i % 3) = H.at<double>(i / 3, i % 3);
  return out;
}

Expected<void> RunSet(const CalibrationStudyInputs& in, const BoardSet& set,
                      std::vector<Measurement>& out) {
  const auto files =
      Photos(fs::path(in.data_dir) / set.folder, set.prefixes, in.max_images_per_set);
  const camera::TargetDescription board =
      camera::TargetDescription::Chessboard(set.cols, set.rows, 1.0);
  const std::vector<Point2> model = camera::ModelPoints(board);
  int found = 0, fitted = 0;
  double ratio_sum = 0.0, ratio_max = 0.0, ours_sum = 0.0, theirs_sum = 0.0;
  for (const auto& file : files) {
    auto image = ReadColorImage(file.string());
    if (!image) return tl::unexpected(image.error());
    auto corners = camera::DetectChessboard(*image, set.cols, set.rows);
    if (!corners) continue;
    ++found;
    auto theirs_h = OpenCvHomography(model, *corners);
    auto fit = camera::CalibrateFloor(board, {*corners});
    if (!theirs_h || !fit) continue;
    ++fitted;
    const double ours = camera::ReprojectionRmsPx(fit->H_image_floor, model, *corners);
    const double theirs = camera::ReprojectionRmsPx(*theirs_h, model, *corners);
    ours_sum += ours;
    theirs_sum += theirs;
    ratio_sum += ours / theirs;
    ratio_max = std::max(ratio_max, ours / theirs);
  }
  const int photos = static_cast<int>(files.size());
  const double d = fitted > 0 ? fitted : 1;
  const std::string c = set.label;
  out.push_back({"calibration", "boards found", c,
                 photos > 0 ? static_cast<double>(found) / photos : 0.0, photos});
  out.push_back({"calibration", "RMS reprojection px, floornav", c, ours_sum / d, fitted});
  out.push_back({"calibration", "RMS reprojection px, OpenCV", c, theirs_sum / d, fitted});
  out.push_back({"calibration", "RMS ratio floornav/OpenCV, mean", c, ratio_sum / d, fitted});
  out.push_back({"calibration", "RMS ratio floornav/OpenCV, worst", c, ratio_max, fitted});
  return {};
}

}  // namespace

Expected<std::vector<Measurement>> RunCalibrationStudy(const CalibrationStudyInputs& in,
                                                       const ProgressFn& progress) {
  const BoardSet sets[] = {
      {"birdseye floor board 12x12", "vision/floor-chessboards/birdseye", {"IMG_"}, 12, 12},
      {"OpenCV sample boards 9x6", "vision/opencv-chessboards", {"left", "right"}, 9, 6},
  };
  std::vector<Measurement> out;
  for (const auto& set : sets) {
    if (progress) progress(fmt::format("calibration: {}", set.label));
    if (auto ok = RunSet(in, set, out); !ok) return tl::unexpected(ok.error());
  }
  return out;
}

}  // namespace floornav::eval::studies
