#include "floornav/camera/square_detector.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/LU>

#include "floornav/camera/testing/synthetic_floor.h"

namespace floornav::camera {
namespace {

using testing::FloorScene;
using ::testing::HasSubstr;
using testing::SyntheticMount;

std::array<Point2, 4> TrueVertices(const Eigen::Matrix3d& H, const Pose2& square, double side) {
  std::array<Point2, 4> out;
  const Point2 model[4] = {{0, 0}, {side, 0}, {side, side}, {0, side}};
  for (int i = 0; i < 4; ++i) out[i] = testing::ProjectBase(H, square * model[i]);
  return out;
}

// Largest vertex error under the best cyclic relabelling (which vertex is "0" is a convention).
double MaxVertexError(const std::array<Point2, 4>& truth, const std::array<Point2, 4>& found) {
  double best = 1e9;
  for (int shift = 0; shift < 4; ++shift) {
    for (int dir : {1, -1}) {
      double worst = 0;
      for (int i = 0; i < 4; ++i) {
        worst = std::max(worst, Distance(truth[i], found[((shift + dir * i) % 4 + 4) % 4]));
      }
      best = std::min(best, worst);
    }
  }
  return best;
}

TEST(SquareDetectorTest, FindsTheSquareWithSubPixelVertices) {
  const SyntheticMount mount;
  const Eigen::Matrix3d H = testing::TrueHImageBase(mount);
  FloorScene scene;
  scene.squares = {Pose2{0.9, -0.15, 0.3}};
  const cv::Mat image = testing::RenderFloor(H, mount.width_px, mount.height_px, scene);
  auto found = DetectSquare(image);
  ASSERT_TRUE(found.has_value()) << found.error().message;
  EXPECT_LT(MaxVertexError(TrueVertices(H, scene.squares[0], 0.21), found->vertices_px), 0.25);
  EXPECT_GT(found->contrast, 60);
}

// The pixel convention (docs/calibration.md): pixel (u, v) covers [u - 0.5, u + 0.5] x
// [v - 0.5, v + 0.5], its centre at the integer coordinates, as in OpenCV. The synthetic
// renderer integrates each pixel over that area; the detected vertices then show no offset
// on average over placements (a half-pixel convention slip would show as 0.5 px in x and y).
TEST(SquareDetectorTest, VerticesHaveNoHalfPixelOffset) {
  const SyntheticMount mount;
  const Eigen::Matrix3d H = testing::TrueHImageBase(mount);
  Point2 sum;
  int count = 0;
  for (const Pose2& pose : {Pose2{0.9, -0.15, 0.3}, Pose2{1.2, 0.1, -0.4}, Pose2{1.0, -0.3, 0.9},
                            Pose2{1.5, 0.2, 0.1}, Pose2{0.8, 0.0, -1.2}}) {
    FloorScene scene;
    scene.squares = {pose};
    auto found = DetectSquare(testing::RenderFloor(H, mount.width_px, mount.height_px, scene));
    ASSERT_TRUE(found.has_value()) << found.error().message;
    const auto truth = TrueVertices(H, pose, 0.21);
    for (const Point2& v : found->vertices_px) {
      // Nearest true vertex (the labelling is the detector's).
      Point2 nearest = truth[0];
      for (const Point2& t : truth) {
        if (Distance(t, v) < Distance(nearest, v)) nearest = t;
      }
      sum += v - nearest;
      ++count;
    }
  }
  const Point2 mean = sum / static_cast<double>(count);
  EXPECT_LT(std::abs(mean.x), 0.05) << "mean vertex offset x " << mean.x << " px";
  EXPECT_LT(std::abs(mean.y), 0.05) << "mean vertex offset y " << mean.y << " px";
}

TEST(SquareDetectorTest, ToleratesUnevenLightTexturedFloorAndADirtySquare) {
  const SyntheticMount mount{.height_m = 0.45, .pitch_deg = 25};
  const Eigen::Matrix3d H = testing::TrueHImageBase(mount);
  FloorScene scene;
  scene.squares = {Pose2{1.4, 0.2, -0.5}};
  scene.light_gradient = 0.9;
  scene.texture = 45;
  scene.dirt = true;
  scene.noise_sigma = 4;
  const cv::Mat image = testing::RenderFloor(H, mount.width_px, mount.height_px, scene);
  auto found = DetectSquare(image);
  ASSERT_TRUE(found.has_value()) << found.error().message;
  EXPECT_LT(MaxVertexError(TrueVertices(H, scene.squares[0], 0.21), found->vertices_px), 0.5);
}

TEST(SquareDetectorTest, VerticesStartNearestTheBottomRightAndRunCounterClockwiseOnScreen) {
  const SyntheticMount mount;
  const Eigen::Matrix3d H = testing::TrueHImageBase(mount);
  FloorScene scene;
  scene.squares = {Pose2{0.8, 0.1, 0.0}};
  auto found = DetectSquare(testing::RenderFloor(H, mount.width_px, mount.height_px, scene));
  ASSERT_TRUE(found.has_value()) << found.error().message;
  const auto& v = found->vertices_px;
  for (int i = 1; i < 4; ++i) EXPECT_GE(v[0].x + v[0].y, v[i].x + v[i].y);
  double area = 0;
  for (int i = 0; i < 4; ++i) area += Cross(v[i], v[(i + 1) % 4]);
  EXPECT_LT(area, 0);
  // Edge 0->1 points away from the camera (up in the image), edge 0->3 to the left.
  EXPECT_LT(v[1].y, v[0].y);
  EXPECT_LT(v[3].x, v[0].x);
}

TEST(SquareDetectorTest, RejectsASquareCutByTheImageBorder) {
  const SyntheticMount mount;
  const Eigen::Matrix3d H = testing::TrueHImageBase(mount);
  FloorScene scene;
  // Straddles the bottom edge of the view.
  const Point2 bottom = [&] {
    const Eigen::Vector3d q = H.inverse() * Eigen::Vector3d(384, 511, 1);
    return Point2{q.x() / q.z(), q.y() / q.z()};
  }();
  scene.squares = {Pose2{bottom.x - 0.08, bottom.y - 0.1, 0.0}};
  auto found = DetectSquare(testing::RenderFloor(H, mount.width_px, mount.height_px, scene));
  ASSERT_FALSE(found.has_value());
  EXPECT_EQ(found.error().code, ErrorCode::kIllPosed);
  EXPECT_THAT(found.error().message, HasSubstr("border"));
}

TEST(SquareDetectorTest, RejectsTwoCandidateSquares) {
  const SyntheticMount mount;
  const Eigen::Matrix3d H = testing::TrueHImageBase(mount);
  FloorScene scene;
  scene.squares = {Pose2{0.9, 0.25, 0.0}, Pose2{0.9, -0.35, 0.2}};
  auto found = DetectSquare(testing::RenderFloor(H, mount.width_px, mount.height_px, scene));
  ASSERT_FALSE(found.has_value());
  EXPECT_THAT(found.error().message, HasSubstr("two candidate squares"));
}

TEST(SquareDetectorTest, RejectsAFloorWithNothingSquareLike) {
  const SyntheticMount mount;
  FloorScene scene;
  scene.texture = 40;
  auto found = DetectSquare(
      testing::RenderFloor(testing::TrueHImageBase(mount), mount.width_px, mount.height_px, scene));
  ASSERT_FALSE(found.has_value());
  EXPECT_THAT(found.error().message, HasSubstr("nothing square-like"));
}

TEST(SquareDetectorTest, RejectsAnEmptyImage) {
  auto found = DetectSquare(cv::Mat());
  ASSERT_FALSE(found.has_value());
  EXPECT_EQ(found.error().code, ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace floornav::camera
