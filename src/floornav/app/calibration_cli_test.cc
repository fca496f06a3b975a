// The calibration commands end to end: rendered views of a white square -> calibrate floor ->
// calibrate robot -> project, plus the bad inputs a user meets.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "floornav/app/testing_cli.h"
#include "floornav/camera/camera_file.h"
#include "floornav/camera/testing/synthetic_floor.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::app {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::RunFloornav;

const Pose2 kSquareOdom{1.0, -0.1, 0.25};
// The procedure docs/calibration.md asks of a user: at each stop of a straight line backwards,
// a view ahead, views turned in place each way, and a view turned back before the next move.
const std::vector<Pose2> kPoses = {{0, 0, 0},    {0, 0, 0.14},    {0, 0, -0.14},    {0, 0, 0},
                                   {-0.2, 0, 0}, {-0.2, 0, 0.14}, {-0.2, 0, -0.14}, {-0.2, 0, 0},
                                   {-0.4, 0, 0}, {-0.4, 0, 0.14}, {-0.4, 0, -0.14}};

// Renders the views once per test binary run into a folder.
class CalibrationCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new floornav::testing::TempDir();
    const camera::testing::SyntheticMount mount;
    const Eigen::Matrix3d H = camera::testing::TrueHImageBase(mount);
    std::ofstream csv(dir_->File("views.csv"));
    csv << "image,x_m,y_m,yaw_rad\n";
    // Odometry as a robot reports it: each motion's turn read 5% long plus 0.3 deg, each
    // straight move 1% long; the errors accumulate from view to view.
    Pose2 odom = kPoses[0];
    for (std::size_t i = 0; i < kPoses.size(); ++i) {
      if (i > 0) {
        const Pose2 step = Inverse(kPoses[i - 1]) * kPoses[i];
        odom = odom * Pose2{1.01 * step.x, 1.01 * step.y,
                            1.05 * step.yaw_rad + (step.yaw_rad != 0 ? 0.005 : 0.0)};
      }
      camera::testing::FloorScene scene;
      scene.squares = {Inverse(kPoses[i]) * kSquareOdom};
      scene.seed = 50 + i;
      const std::string name = "view" + std::to_string(i) + ".png";
      cv::imwrite(dir_->File(name),
                  camera::testing::RenderFloor(H, mount.width_px, mount.height_px, scene));
      csv << name << "," << odom.x << "," << odom.y << "," << odom.yaw_rad << "\n";
    }
    // Bad inputs.
    camera::testing::FloorScene empty;
    cv::imwrite(dir_->File("no_square.png"),
                camera::testing::RenderFloor(H, mount.width_px, mount.height_px, empty));
    cv::imwrite(dir_->File("small.png"), cv::Mat(240, 320, CV_8UC3, cv::Scalar(90, 90, 90)));
    std::ofstream(dir_->File("corrupt.png")) << "not an image at all";
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }

  static std::string Views() {
    std::string out;
    for (std::size_t i = 0; i < kPoses.size(); ++i)
      out += " " + F("view" + std::to_string(i) + ".png");
    return out;
  }
  static std::string F(const std::string& name) { return dir_->File(name); }

  static floornav::testing::TempDir* dir_;
};

floornav::testing::TempDir* CalibrationCliTest::dir_ = nullptr;

TEST_F(CalibrationCliTest, FloorThenRobotThenProjectGivesTheTrueFloorPoint) {
  auto floor = RunFloornav(FLOORNAV_EXE,
                           "calibrate floor --square 0.21" + Views() + " -o " + F("floor.yaml"));
  ASSERT_EQ(floor.exit_code, 0) << floor.err;
  EXPECT_THAT(floor.out, HasSubstr("segment length error"));
  auto robot =
      RunFloornav(FLOORNAV_EXE, "calibrate robot --floor " + F("floor.yaml") + " --views " +
                                    F("views.csv") + " -o " + F("camera.yaml"));
  ASSERT_EQ(robot.exit_code, 0) << robot.err;
  EXPECT_THAT(robot.out, HasSubstr("alpha"));
  // A floor point 2 m ahead, 0.3 m left, through the true camera to a pixel and back.
  const camera::testing::SyntheticMount mount;
  const Point2 px =
      camera::testing::ProjectBase(camera::testing::TrueHImageBase(mount), {2.0, 0.3});
  auto project =
      RunFloornav(FLOORNAV_EXE, "--json project --camera " + F("camera.yaml") + " --pixel " +
                                    std::to_string(px.x) + "," + std::to_string(px.y));
  ASSERT_EQ(project.exit_code, 0) << project.err;
  const auto j = nlohmann::json::parse(project.out);
  EXPECT_FALSE(j["above_horizon"].get<bool>());
  EXPECT_NEAR(j["point"][0].get<double>(), 2.0, 0.01);
  EXPECT_NEAR(j["point"][1].get<double>(), 0.3, 0.01);
  auto back =
      RunFloornav(FLOORNAV_EXE, "project --camera " + F("camera.yaml") + " --point 2.0,0.3");
  ASSERT_EQ(back.exit_code, 0) << back.err;
  EXPECT_THAT(back.out, HasSubstr("-> pixel"));
}

TEST_F(CalibrationCliTest, JsonPrintsResidualsAndParameters) {
  auto floor =
      RunFloornav(FLOORNAV_EXE, "calibrate floor" + Views() + " -o " + F("f2.yaml") + " --json");
  ASSERT_EQ(floor.exit_code, 0) << floor.err;
  const auto j = nlohmann::json::parse(floor.out);
  EXPECT_EQ(j["phase1"]["images"].get<int>(), static_cast<int>(kPoses.size()));
  EXPECT_EQ(j["phase1"]["segments"].size(), 6 * kPoses.size());
  EXPECT_LT(j["phase1"]["reprojection_rms_px"].get<double>(), 0.5);
  EXPECT_EQ(j["camera"]["H_image_floor"].size(), 9u);
  auto robot = RunFloornav(FLOORNAV_EXE, "--json calibrate robot --floor " + F("f2.yaml") +
                                             " --views " + F("views.csv") + " -o " + F("c2.yaml"));
  ASSERT_EQ(robot.exit_code, 0) << robot.err;
  const auto r = nlohmann::json::parse(robot.out);
  EXPECT_TRUE(r["phase2"].contains("alpha_rad"));
  EXPECT_EQ(r["phase2"]["point_spread_mm"].size(), 4u);
}

TEST_F(CalibrationCliTest, PixelAboveTheHorizonIsSaidSo) {
  auto floor = RunFloornav(FLOORNAV_EXE, "calibrate floor" + Views() + " -o " + F("f3.yaml"));
  ASSERT_EQ(floor.exit_code, 0) << floor.err;
  auto r = RunFloornav(FLOORNAV_EXE, "project --camera " + F("f3.yaml") + " --pixel=384,-5000");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("above the horizon"));
}

TEST_F(CalibrationCliTest, ImageWithoutSquareFailsNamingTheImageAndWritesNothing) {
  auto r = RunFloornav(FLOORNAV_EXE, "calibrate floor " + F("view0.png") + " " +
                                         F("no_square.png") + " -o " + F("none.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("no_square.png"));
  EXPECT_THAT(r.err, HasSubstr("nothing square-like"));
  EXPECT_FALSE(fs::exists(F("none.yaml")));
}

TEST_F(CalibrationCliTest, CorruptAndMissingImagesFail) {
  auto corrupt =
      RunFloornav(FLOORNAV_EXE, "calibrate floor " + F("corrupt.png") + " -o " + F("x.yaml"));
  EXPECT_EQ(corrupt.exit_code, 1);
  EXPECT_THAT(corrupt.err, HasSubstr("corrupt.png"));
  auto missing =
      RunFloornav(FLOORNAV_EXE, "calibrate floor " + F("nope.png") + " -o " + F("x.yaml"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, HasSubstr("nope.png"));
  EXPECT_FALSE(fs::exists(F("x.yaml")));
}

TEST_F(CalibrationCliTest, ImageSizesDifferingBetweenViewsFail) {
  auto r = RunFloornav(FLOORNAV_EXE, "calibrate floor " + F("view0.png") + " " + F("small.png") +
                                         " -o " + F("x.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("differs"));
  EXPECT_FALSE(fs::exists(F("x.yaml")));
}

TEST_F(CalibrationCliTest, BadViewsFilesFailWithTheirLine) {
  auto floor = RunFloornav(FLOORNAV_EXE, "calibrate floor" + Views() + " -o " + F("f4.yaml"));
  ASSERT_EQ(floor.exit_code, 0) << floor.err;
  std::ofstream(F("missing.csv")) << "view0.png,0,0,0\nview1.png,0.1,0\n";
  auto r = RunFloornav(FLOORNAV_EXE, "calibrate robot --floor " + F("f4.yaml") + " --views " +
                                         F("missing.csv") + " -o " + F("c4.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("missing.csv:2"));
  std::ofstream(F("nan.csv")) << "view0.png,0,0,0\nview1.png,0.1,nan,0\n";
  auto n = RunFloornav(FLOORNAV_EXE, "calibrate robot --floor " + F("f4.yaml") + " --views " +
                                         F("nan.csv") + " -o " + F("c4.yaml"));
  EXPECT_EQ(n.exit_code, 1);
  EXPECT_THAT(n.err, HasSubstr("finite"));
  EXPECT_FALSE(fs::exists(F("c4.yaml")));
}

TEST_F(CalibrationCliTest, ViewsWithoutRotationAreIllPosed) {
  auto floor = RunFloornav(FLOORNAV_EXE, "calibrate floor" + Views() + " -o " + F("f5.yaml"));
  ASSERT_EQ(floor.exit_code, 0) << floor.err;
  std::ofstream(F("straight.csv")) << "view0.png,0,0,0\nview1.png,0,0,0\nview2.png,0,0,0\n";
  auto r = RunFloornav(FLOORNAV_EXE, "calibrate robot --floor " + F("f5.yaml") + " --views " +
                                         F("straight.csv") + " -o " + F("c5.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("ill-posed"));
  EXPECT_FALSE(fs::exists(F("c5.yaml")));
}

TEST_F(CalibrationCliTest, CameraFileWithSingularHomographyIsRejected) {
  std::ofstream(F("singular.yaml")) << "floornav_camera_version: 1\nimage_width: 768\n"
                                       "image_height: 512\ntarget: {type: square, size_m: 0.21}\n"
                                       "H_image_floor: [1, 2, 3, 2, 4, 6, 0, 0, 1]\n"
                                       "H_floor_image: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n";
  auto r = RunFloornav(FLOORNAV_EXE, "project --camera " + F("singular.yaml") + " --pixel 1,2");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("singular"));
}

TEST_F(CalibrationCliTest, UsageErrors) {
  EXPECT_EQ(RunFloornav(FLOORNAV_EXE, "calibrate").exit_code, 2);
  EXPECT_EQ(RunFloornav(FLOORNAV_EXE, "calibrate floor -o x.yaml").exit_code, 2);
  auto board = RunFloornav(FLOORNAV_EXE, "calibrate floor --chessboard 9by6 --square-size 0.025 " +
                                             F("view0.png") + " -o " + F("x.yaml"));
  EXPECT_EQ(board.exit_code, 2);
  EXPECT_THAT(board.err, HasSubstr("COLSxROWS"));
  auto both = RunFloornav(FLOORNAV_EXE, "project --camera c.yaml --pixel 1,2 --point 1,2");
  EXPECT_EQ(both.exit_code, 2);
  auto bad = RunFloornav(FLOORNAV_EXE, "project --camera c.yaml --pixel 1");
  EXPECT_EQ(bad.exit_code, 2);
}

TEST(CalibrationCliRealTest, ChessboardFloorCalibrationOnRealPhotos) {
  FLOORNAV_REQUIRE_DATA("vision/floor-chessboards/birdseye/IMG_0214.jpg");
  floornav::testing::TempDir dir;
  const std::string data =
      floornav::testing::DataPath("vision/floor-chessboards/birdseye").string();
  // The upright photo: the floor fills the bottom of the image.
  auto r = RunFloornav(FLOORNAV_EXE, "--json calibrate floor --chessboard 12x12 --square-size 1 " +
                                         data + "/IMG_0214.jpg -o " + dir.File("floor.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_LT(j["phase1"]["reprojection_rms_px"].get<double>(), 1.0);
  EXPECT_TRUE(camera::LoadCameraFile(dir.File("floor.yaml")).has_value());
  // The landscape copy is the same photo turned 90 degrees: its bottom edge is not floor, so
  // the camera file is refused (the robot relies on the bottom of the image) and not written.
  auto turned = RunFloornav(FLOORNAV_EXE, "calibrate floor --chessboard 12x12 --square-size 1 " +
                                              data + "/IMG_0214L.jpg --intrinsics " + data +
                                              "/intrinsics.xml -o " + dir.File("turned.yaml"));
  EXPECT_EQ(turned.exit_code, 1);
  EXPECT_THAT(turned.err, HasSubstr("horizon"));
  EXPECT_FALSE(fs::exists(dir.File("turned.yaml")));
}

}  // namespace
}  // namespace floornav::app
