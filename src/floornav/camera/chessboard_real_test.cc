// Real photos: on the same detected chessboard corners, the RMS reprojection error of floornav's
// fitted homography is within 5% of OpenCV's findHomography (least squares, then its LM
// refinement). Boards: floor-chessboards/birdseye (12x12 inner corners, a board on a tiled floor
// seen from ahead, the paper's situation) and opencv-chessboards (9x6). Square units.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/calib3d.hpp>

#include "floornav/camera/calibration.h"
#include "floornav/camera/target.h"
#include "floornav/core/image_io.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::camera {
namespace {

namespace fs = std::filesystem;

struct Comparison {
  int images = 0;
  double worst_ratio = 0;
};

Comparison CompareOnFolder(const fs::path& dir, const std::string& prefix, int cols, int rows,
                           int max_images) {
  Comparison c;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) == 0 && e.path().extension() == ".jpg") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  const TargetDescription board = TargetDescription::Chessboard(cols, rows, 1.0);
  const std::vector<Point2> model = ModelPoints(board);
  std::vector<cv::Point2f> model_cv;
  for (const auto& m : model) model_cv.emplace_back(m.x, m.y);
  for (const auto& file : files) {
    if (c.images >= max_images) break;
    auto image = ReadColorImage(file.string());
    EXPECT_TRUE(image.has_value());
    if (!image) continue;
    auto corners = DetectChessboard(*image, cols, rows);
    if (!corners) {
      std::printf("%s: board not found (%s)\n", file.filename().c_str(),
                  corners.error().message.c_str());
      continue;
    }
    std::vector<cv::Point2f> px;
    for (const auto& p : *corners) px.emplace_back(p.x, p.y);
    const cv::Mat Hcv = cv::findHomography(model_cv, px, 0);
    EXPECT_FALSE(Hcv.empty());
    if (Hcv.empty()) continue;
    Eigen::Matrix3d H_opencv;
    for (int i = 0; i < 9; ++i) H_opencv(i / 3, i % 3) = Hcv.at<double>(i / 3, i % 3);
    auto fit = CalibrateFloor(board, {*corners});
    EXPECT_TRUE(fit.has_value()) << fit.error().message;
    if (!fit) continue;
    const double ours = ReprojectionRmsPx(fit->H_image_floor, model, *corners);
    const double theirs = ReprojectionRmsPx(H_opencv, model, *corners);
    auto lengths = CalibrateFloor(board, {*corners}, {.method = "lengths"});
    const double ours_lengths =
        lengths ? ReprojectionRmsPx(lengths->H_image_floor, model, *corners) : -1;
    std::printf(
        "%-16s %2dx%-2d rms reprojection: floornav %.4f px, OpenCV %.4f px (ratio %.4f); "
        "lengths-only fit %.4f px, first-guess DLT %.4f px\n",
        file.filename().c_str(), cols, rows, ours, theirs, ours / theirs, ours_lengths,
        fit->dlt_reprojection_rms_px);
    EXPECT_LE(ours, 1.05 * theirs) << file;
    c.worst_ratio = std::max(c.worst_ratio, ours / theirs);
    ++c.images;
  }
  return c;
}

int MaxImages() { return std::getenv("FLOORNAV_SANITIZED") ? 3 : 100; }

TEST(ChessboardRealTest, BirdseyeFloorBoardMatchesOpenCvFindHomography) {
  FLOORNAV_REQUIRE_DATA("vision/floor-chessboards/birdseye");
  const auto c = CompareOnFolder(floornav::testing::DataPath("vision/floor-chessboards/birdseye"),
                                 "IMG_", 12, 12, MaxImages());
  EXPECT_GE(c.images, 3);
  std::printf("birdseye: %d images, worst ratio %.4f\n", c.images, c.worst_ratio);
}

TEST(ChessboardRealTest, OpenCvSampleBoardsMatchOpenCvFindHomography) {
  FLOORNAV_REQUIRE_DATA("vision/opencv-chessboards");
  const auto dir = floornav::testing::DataPath("vision/opencv-chessboards");
  const auto left = CompareOnFolder(dir, "left", 9, 6, MaxImages());
  const auto right = CompareOnFolder(dir, "right", 9, 6, MaxImages());
  EXPECT_GE(left.images + right.images, std::min(10, 2 * MaxImages()));
  std::printf("opencv samples: %d images, worst ratio %.4f\n", left.images + right.images,
              std::max(left.worst_ratio, right.worst_ratio));
}

}  // namespace
}  // namespace floornav::camera
