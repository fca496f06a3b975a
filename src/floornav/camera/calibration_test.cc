#include "floornav/camera/calibration.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cstdlib>
#include <random>

#include "floornav/camera/floor_camera.h"
#include "floornav/camera/square_detector.h"
#include "floornav/camera/testing/synthetic_floor.h"

namespace floornav::camera {
namespace {

using testing::FloorScene;
using ::testing::HasSubstr;
using testing::SyntheticMount;

const TargetDescription kSquare = TargetDescription::Square(0.21);

bool Sanitized() { return std::getenv("FLOORNAV_SANITIZED") != nullptr; }

Point2 ApplyHom(const Eigen::Matrix3d& H, Point2 p) {
  const Eigen::Vector3d q = H * Eigen::Vector3d(p.x, p.y, 1);
  return {q.x() / q.z(), q.y() / q.z()};
}

std::vector<Point2> ProjectSquare(const Eigen::Matrix3d& H_image_base, const Pose2& T_base_square,
                                  double side, std::mt19937_64* rng = nullptr, double sigma = 0) {
  std::vector<Point2> out;
  std::normal_distribution<double> n(0, sigma);
  for (const Point2& m : ModelPoints(TargetDescription::Square(side))) {
    Point2 p = testing::ProjectBase(H_image_base, T_base_square * m);
    if (rng && sigma > 0) p += Point2{n(*rng), n(*rng)};
    out.push_back(p);
  }
  return out;
}

// Largest error of floor distances between pixel pairs in the bottom part of the image: the
// gauge-free check of a phase 1 homography (F is free up to a rigid motion).
double MaxDistanceErrorM(const Eigen::Matrix3d& H_fit, const Eigen::Matrix3d& H_true, int w, int h,
                         double v_min) {
  const Eigen::Matrix3d G_fit = H_fit.inverse(), G_true = H_true.inverse();
  std::vector<Point2> px;
  for (double v = v_min; v < h; v += (h - v_min) / 5) {
    for (double u = 0; u < w; u += w / 5.0) px.push_back({u, v});
  }
  double worst = 0;
  for (std::size_t i = 0; i < px.size(); ++i) {
    for (std::size_t j = i + 1; j < px.size(); ++j) {
      const double d_fit = Distance(ApplyHom(G_fit, px[i]), ApplyHom(G_fit, px[j]));
      const double d_true = Distance(ApplyHom(G_true, px[i]), ApplyHom(G_true, px[j]));
      worst = std::max(worst, std::abs(d_fit - d_true));
    }
  }
  return worst;
}

TEST(CalibrateFloorTest, OneExactSquareGivesTheExactHomographyUpToTheFloorFrame) {
  const SyntheticMount mount;
  const Eigen::Matrix3d H = testing::TrueHImageBase(mount);
  const Pose2 square{0.9, -0.1, 0.2};
  auto fit = CalibrateFloor(kSquare, {ProjectSquare(H, square, 0.21)});
  ASSERT_TRUE(fit.has_value()) << fit.error().message;
  // F is the square's frame: H_image_floor = H_image_base * T_base_square.
  const Eigen::Matrix3d T = (Eigen::Matrix3d() << std::cos(0.2), -std::sin(0.2), 0.9, std::sin(0.2),
                             std::cos(0.2), -0.1, 0, 0, 1)
                                .finished();
  Eigen::Matrix3d expected = H * T;
  expected /= expected.norm();
  if (expected(2, 2) * fit->H_image_floor(2, 2) < 0) expected = -expected;
  EXPECT_LT((fit->H_image_floor - expected).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT(fit->segment_max_mm, 1e-5);
  EXPECT_LT(fit->reprojection_max_px, 1e-6);
}

TEST(CalibrateFloorTest, SeveralPlacementsConstrainTheHomographyFarFromTheFirstSquare) {
  const SyntheticMount mount;
  const Eigen::Matrix3d H = testing::TrueHImageBase(mount);
  std::mt19937_64 rng(7);
  const std::vector<Pose2> placements = {{0.8, -0.1, 0.2}, {1.3, 0.3, -0.4}, {1.9, -0.4, 0.7},
                                         {2.6, 0.2, 0.1},  {1.1, -0.6, 1.0}, {2.2, 0.8, -0.2},
                                         {3.1, -0.3, 0.4}, {0.7, 0.4, -0.9}};
  std::vector<std::vector<Point2>> views;
  for (const auto& p : placements) views.push_back(ProjectSquare(H, p, 0.21, &rng, 0.15));
  for (const std::string method : {"lengths", "reprojection"}) {
    auto one = CalibrateFloor(kSquare, {views[0]}, {.method = method});
    auto all = CalibrateFloor(kSquare, views, {.method = method});
    ASSERT_TRUE(one.has_value() && all.has_value());
    const double err_one = MaxDistanceErrorM(one->H_image_floor, H, 768, 512, 100);
    const double err_all = MaxDistanceErrorM(all->H_image_floor, H, 768, 512, 100);
    EXPECT_LT(err_all, 0.5 * err_one) << method;
    EXPECT_LT(err_all, 0.03) << method;
    EXPECT_EQ(all->segments.size(), 6 * placements.size());
    EXPECT_LT(all->reprojection_rms_px, 0.3) << method;
  }
}

TEST(CalibrateFloorTest, DuplicateVerticesAreIllPosed) {
  std::vector<Point2> v = {{100, 400}, {100, 400}, {200, 300}, {100, 300}};
  auto fit = CalibrateFloor(kSquare, {v});
  ASSERT_FALSE(fit.has_value());
  EXPECT_EQ(fit.error().code, ErrorCode::kIllPosed);
  EXPECT_THAT(fit.error().message, HasSubstr("coincide"));
}

TEST(CalibrateFloorTest, CollinearVerticesAreIllPosed) {
  std::vector<Point2> v = {{100, 400}, {150, 400}, {200, 400}, {120, 300}};
  auto fit = CalibrateFloor(kSquare, {v});
  ASSERT_FALSE(fit.has_value());
  EXPECT_EQ(fit.error().code, ErrorCode::kIllPosed);
  EXPECT_THAT(fit.error().message, HasSubstr("collinear"));
}

TEST(CalibrateFloorTest, WrongPointCountAndNaNAreInvalidArguments) {
  auto few = CalibrateFloor(kSquare, {{{1, 2}, {3, 4}, {5, 6}}});
  ASSERT_FALSE(few.has_value());
  EXPECT_EQ(few.error().code, ErrorCode::kInvalidArgument);
  auto nan = CalibrateFloor(kSquare, {{{1, 2}, {30, 4}, {50, NAN}, {1, 60}}});
  ASSERT_FALSE(nan.has_value());
  EXPECT_EQ(nan.error().code, ErrorCode::kInvalidArgument);
  EXPECT_FALSE(CalibrateFloor(kSquare, {}).has_value());
}

// Phase 2 views of a square lying still at T_odom_square, from robot poses.
std::vector<RobotView> ExactRobotViews(const Pose2& T_base_floor, const Pose2& T_odom_square,
                                       const std::vector<Pose2>& poses, int relabel_seed) {
  std::vector<RobotView> views;
  std::mt19937 rng(relabel_seed);
  const auto model = ModelPoints(kSquare);
  for (const auto& T_odom_base : poses) {
    RobotView view;
    view.T_odom_base = T_odom_base;
    const int shift = static_cast<int>(rng() % 4);
    for (int j = 0; j < 4; ++j) {
      const Point2 w = T_odom_square * model[(j + shift) % 4];
      view.points_floor.push_back(Inverse(T_base_floor) * (Inverse(T_odom_base) * w));
    }
    views.push_back(view);
  }
  return views;
}

const std::vector<Pose2> kPoses = {{0, 0, 0},        {-0.4, 0.05, 0.15},  {-0.8, -0.1, -0.2},
                                   {-1.2, 0.1, 0.3}, {-0.3, -0.2, -0.35}, {0.1, 0.1, 0.25}};

TEST(CalibrateRobotTest, RecoversTheFloorToRobotTransformFromExactViews) {
  const Pose2 truth{0.35, -0.22, 0.6};
  auto views = ExactRobotViews(truth, Pose2{1.1, 0.05, 0.3}, kPoses, 3);
  auto fit = CalibrateRobot(views, Symmetries(kSquare));
  ASSERT_TRUE(fit.has_value()) << fit.error().message;
  EXPECT_NEAR(fit->T_base_floor.yaw_rad, truth.yaw_rad, 1e-7);
  EXPECT_NEAR(fit->T_base_floor.x, truth.x, 1e-7);
  EXPECT_NEAR(fit->T_base_floor.y, truth.y, 1e-7);
  EXPECT_LT(fit->spread_max_mm, 1e-3);
}

TEST(CalibrateRobotTest, FindsAlphaAnywhereOnTheCircle) {
  for (double alpha : {-3.0, -1.6, 2.4, 3.1}) {
    const Pose2 truth{0.1, 0.3, alpha};
    auto fit =
        CalibrateRobot(ExactRobotViews(truth, Pose2{1.0, -0.2, 0}, kPoses, 5), Symmetries(kSquare));
    ASSERT_TRUE(fit.has_value());
    EXPECT_NEAR(AngleDifference(fit->T_base_floor.yaw_rad, alpha), 0, 1e-7);
    EXPECT_NEAR(fit->T_base_floor.x, truth.x, 1e-7);
  }
}

TEST(CalibrateRobotTest, NoisyViewsGiveMillimetreAccuracyAndReportTheSpread) {
  const Pose2 truth{0.35, -0.02, 0.05};
  auto views = ExactRobotViews(truth, Pose2{1.1, 0.05, 0.3}, kPoses, 9);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0, 0.001);
  for (auto& v : views) {
    for (auto& p : v.points_floor) p += Point2{n(rng), n(rng)};
  }
  // Exact odometry over long moves: its headings beat the camera's (heading = "odometry").
  Phase2Options exact_odometry;
  exact_odometry.heading = "odometry";
  auto fit = CalibrateRobot(views, Symmetries(kSquare), exact_odometry);
  ASSERT_TRUE(fit.has_value());
  EXPECT_NEAR(fit->T_base_floor.x, truth.x, 0.005);
  EXPECT_NEAR(fit->T_base_floor.y, truth.y, 0.005);
  EXPECT_NEAR(fit->T_base_floor.yaw_rad, truth.yaw_rad, DegToRad(0.3));
  EXPECT_GT(fit->spread_rms_mm, 0.3);
  EXPECT_LT(fit->spread_rms_mm, 3);
  EXPECT_EQ(fit->point_spread_mm.size(), 4u);
}

// The calibration procedure of docs/calibration.md: at each stop of a straight line backwards,
// a view ahead, turned each way in place, and turned back before the next move.
const std::vector<Pose2> kProcedure = {{0, 0, 0},        {0, 0, 0.14},    {0, 0, -0.14},
                                       {0, 0, 0},        {-0.2, 0, 0},    {-0.2, 0, 0.14},
                                       {-0.2, 0, -0.14}, {-0.2, 0, 0},    {-0.4, 0, 0},
                                       {-0.4, 0, 0.14},  {-0.4, 0, -0.14}};

// Odometry that reads every turn 6% long plus 0.4 deg and every move 2% long: its heading
// is 3 degrees off by the last view.
std::vector<Pose2> DriftingOdometry(const std::vector<Pose2>& truth) {
  std::vector<Pose2> odom = {truth[0]};
  for (std::size_t i = 1; i < truth.size(); ++i) {
    const Pose2 step = Inverse(truth[i - 1]) * truth[i];
    const double turn = step.yaw_rad == 0 ? 0.0 : 1.06 * step.yaw_rad + DegToRad(0.4);
    odom.push_back(odom.back() * Pose2{1.02 * step.x, 1.02 * step.y, turn});
  }
  return odom;
}

std::vector<RobotView> WithOdometry(std::vector<RobotView> views, const std::vector<Pose2>& odom) {
  for (std::size_t i = 0; i < views.size(); ++i) views[i].T_odom_base = odom[i];
  return views;
}

TEST(CalibrateRobotTest, CameraHeadingsTolerateAccumulatedOdometryError) {
  const Pose2 truth{0.62, 0.04, 0.03};
  const auto views = WithOdometry(ExactRobotViews(truth, Pose2{1.1, 0.05, 0.3}, kProcedure, 4),
                                  DriftingOdometry(kProcedure));
  auto fit = CalibrateRobot(views, Symmetries(kSquare));
  ASSERT_TRUE(fit.has_value()) << fit.error().message;
  EXPECT_NEAR(fit->T_base_floor.yaw_rad, truth.yaw_rad, DegToRad(0.05));
  EXPECT_NEAR(fit->T_base_floor.x, truth.x, 0.001);
  EXPECT_NEAR(fit->T_base_floor.y, truth.y, 0.001);
  EXPECT_LT(fit->spread_rms_mm, 0.5);
  // The camera saw how far the odometry heading drifted.
  // (8 turns adding up to -0.14 rad.)
  EXPECT_NEAR(fit->heading_correction_deg.back(), -(0.06 * RadToDeg(-0.14) + 8 * 0.4), 0.01);
  // The paper's use of odometry poses as given is far off on the same views.
  Phase2Options paper;
  paper.heading = "odometry";
  paper.refine_step_lengths = false;
  paper.max_spread_mm = 1000;
  auto odometry = CalibrateRobot(views, Symmetries(kSquare), paper);
  ASSERT_TRUE(odometry.has_value()) << odometry.error().message;
  EXPECT_GT(std::abs(AngleDifference(odometry->T_base_floor.yaw_rad, truth.yaw_rad)) +
                Distance(odometry->T_base_floor.translation(), truth.translation()),
            0.02);
}

TEST(CalibrateRobotTest, ATargetThatTurnedBetweenViewsIsNamed) {
  auto views = ExactRobotViews({0.6, 0, 0}, Pose2{1.1, 0.05, 0.3}, kProcedure, 4);
  // Someone kicked the square before the last view: it turned 20 degrees.
  const auto moved = ExactRobotViews({0.6, 0, 0}, Pose2{1.1, 0.05, 0.65}, kProcedure, 4);
  views.back() = moved.back();
  auto fit = CalibrateRobot(views, Symmetries(kSquare));
  ASSERT_FALSE(fit.has_value());
  EXPECT_EQ(fit.error().code, ErrorCode::kIllPosed);
  EXPECT_THAT(fit.error().message, HasSubstr("view 10"));
  EXPECT_THAT(fit.error().message, HasSubstr("did the target move"));
}

TEST(CalibrateRobotTest, AViewFarFromTheOthersIsDropped) {
  const Pose2 truth{0.6, -0.03, 0.02};
  auto views = ExactRobotViews(truth, Pose2{1.1, 0.05, 0.3}, kProcedure, 4);
  for (auto& p : views[6].points_floor) p += Point2{0.03, 0.01};  // a bad odometry reading
  auto fit = CalibrateRobot(views, Symmetries(kSquare));
  ASSERT_TRUE(fit.has_value()) << fit.error().message;
  EXPECT_EQ(fit->dropped_views, std::vector<int>{6});
  EXPECT_GT(fit->view_spread_mm[6], 20);
  EXPECT_NEAR(fit->T_base_floor.yaw_rad, truth.yaw_rad, DegToRad(0.05));
  EXPECT_NEAR(fit->T_base_floor.x, truth.x, 0.001);
  EXPECT_NEAR(fit->T_base_floor.y, truth.y, 0.001);
}

TEST(CalibrateRobotTest, ViewsThatDisagreeAreRejectedNamingTheWorst) {
  auto views = ExactRobotViews({0.6, 0, 0}, Pose2{1.1, 0.05, 0.3}, kProcedure, 4);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0, 0.03);
  for (auto& v : views) {
    const Point2 shift{n(rng), n(rng)};
    for (auto& p : v.points_floor) p += shift;
  }
  auto fit = CalibrateRobot(views, Symmetries(kSquare));
  ASSERT_FALSE(fit.has_value());
  EXPECT_EQ(fit.error().code, ErrorCode::kIllPosed);
  EXPECT_THAT(fit.error().message, HasSubstr("disagree"));
  EXPECT_THAT(fit.error().message, HasSubstr("worst view"));
}

TEST(CalibrateRobotTest, ViewsWithoutRotationAreIllPosed) {
  std::vector<Pose2> poses = {{0, 0, 0.1}, {-0.5, 0, 0.1}, {-1.0, 0.2, 0.1}};
  auto fit = CalibrateRobot(ExactRobotViews({0.3, 0, 0}, {1, 0, 0}, poses, 1), Symmetries(kSquare));
  ASSERT_FALSE(fit.has_value());
  EXPECT_EQ(fit.error().code, ErrorCode::kIllPosed);
  EXPECT_THAT(fit.error().message, HasSubstr("rotation"));
}

TEST(CalibrateRobotTest, OneViewIsNotEnough) {
  auto fit =
      CalibrateRobot(ExactRobotViews({0.3, 0, 0}, {1, 0, 0}, {{0, 0, 0}}, 1), Symmetries(kSquare));
  ASSERT_FALSE(fit.has_value());
  EXPECT_EQ(fit.error().code, ErrorCode::kInvalidArgument);
}

// The whole procedure on rendered images: detect, phase 1 on every view, phase 2, then check
// floor points up to 3 m against the true camera.
struct EndToEnd {
  double median_error_m = 0;
  double max_error_m = 0;
  Pose2 fitted;
  Pose2 truth;
};

EndToEnd RunEndToEnd(const SyntheticMount& mount, const std::vector<Pose2>& poses,
                     const Pose2& T_odom_square) {
  const Eigen::Matrix3d H_image_base = testing::TrueHImageBase(mount);
  std::vector<std::vector<Point2>> pixels;
  std::vector<Pose2> odom;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    FloorScene scene;
    scene.squares = {Inverse(poses[i]) * T_odom_square};
    scene.seed = 100 + i;
    const cv::Mat image =
        testing::RenderFloor(H_image_base, mount.width_px, mount.height_px, scene);
    auto found = DetectSquare(image);
    EXPECT_TRUE(found.has_value()) << "view " << i << ": " << found.error().message;
    if (!found) continue;
    pixels.push_back({found->vertices_px.begin(), found->vertices_px.end()});
    odom.push_back(poses[i]);
  }
  EndToEnd out;
  auto floor = CalibrateFloor(kSquare, pixels);
  EXPECT_TRUE(floor.has_value());
  if (!floor) return out;
  auto cam0 = MakeFloorCamera(mount.width_px, mount.height_px, floor->H_image_floor, {});
  std::vector<RobotView> views;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    RobotView v{odom[i], {}};
    for (const auto& p : pixels[i]) v.points_floor.push_back(*PixelToFloor(*cam0, p));
    views.push_back(v);
  }
  // Exact odometry, views spread over a metre: odometry's headings are better than the
  // camera's, which phase 1's small floor distortions bias far apart (heading = "odometry").
  Phase2Options exact_odometry;
  exact_odometry.heading = "odometry";
  auto robot = CalibrateRobot(views, Symmetries(kSquare), exact_odometry);
  EXPECT_TRUE(robot.has_value()) << robot.error().message;
  if (!robot) return out;
  auto camera =
      MakeFloorCamera(mount.width_px, mount.height_px, floor->H_image_floor, robot->T_base_floor);
  // True F: the square of view 0 with the detector's labelling (vertex 0 and the 0->1 edge).
  const Pose2 T_base_square0 = Inverse(poses[0]) * T_odom_square;
  const auto model = ModelPoints(kSquare);
  int label0 = 0;
  for (int j = 0; j < 4; ++j) {
    if (Distance(testing::ProjectBase(H_image_base, T_base_square0 * model[j]), pixels[0][0]) <
        Distance(testing::ProjectBase(H_image_base, T_base_square0 * model[label0]), pixels[0][0]))
      label0 = j;
  }
  const Point2 v0 = T_base_square0 * model[label0];
  const Point2 v1 = T_base_square0 * model[(label0 + 1) % 4];
  out.truth = {v0.x, v0.y, std::atan2(v1.y - v0.y, v1.x - v0.x)};
  out.fitted = robot->T_base_floor;
  std::vector<double> errors;
  for (double x = 0.3; x <= 3.0; x += 0.1) {
    for (double y = -1.5; y <= 1.5; y += 0.1) {
      const Point2 p = testing::ProjectBase(H_image_base, {x, y});
      const Eigen::Vector3d q = H_image_base * Eigen::Vector3d(x, y, 1);
      if (q.z() <= 0 || p.x < 0 || p.y < 0 || p.x > mount.width_px - 1 || p.y > mount.height_px - 1)
        continue;
      auto b = PixelToBase(*camera, p);
      errors.push_back(b ? Distance(*b, {x, y}) : 1e9);
    }
  }
  std::sort(errors.begin(), errors.end());
  out.median_error_m = errors[errors.size() / 2];
  out.max_error_m = errors.back();
  return out;
}

TEST(CalibrationEndToEndTest, RenderedViewsGiveCentimetreFloorPointsOnSeveralMounts) {
  std::vector<SyntheticMount> mounts = {
      SyntheticMount{},
      SyntheticMount{.focal_px = 480, .height_m = 0.40, .pitch_deg = 24, .yaw_deg = -2.0},
      SyntheticMount{
          .focal_px = 600, .height_m = 1.00, .pitch_deg = 42, .position_base = {-0.05, 0.03}},
  };
  if (Sanitized()) mounts.resize(1);
  const std::vector<Pose2> poses = {{0, 0, 0},           {-0.4, 0.05, 0.12}, {-0.8, -0.1, -0.15},
                                    {-1.1, 0.1, 0.1},    {-0.3, -0.1, -0.3}, {-0.6, 0.2, 0.25},
                                    {-1.0, -0.1, -0.05}, {0.1, 0.05, 0.2}};
  for (const auto& mount : mounts) {
    SCOPED_TRACE(::testing::Message()
                 << "mount h=" << mount.height_m << " pitch=" << mount.pitch_deg);
    const EndToEnd r = RunEndToEnd(mount, poses, Pose2{1.0, -0.1, 0.25});
    EXPECT_LT(r.median_error_m, 0.01);
    EXPECT_LT(r.max_error_m, 0.03);
    EXPECT_NEAR(AngleDifference(r.fitted.yaw_rad, r.truth.yaw_rad), 0, DegToRad(0.2));
    EXPECT_NEAR(r.fitted.x, r.truth.x, 0.005);
    EXPECT_NEAR(r.fitted.y, r.truth.y, 0.005);
    std::printf(
        "mount h=%.2f pitch=%.0f: median %.2f mm, max %.2f mm, alpha err %.3f deg, dx err %.2f mm, "
        "dy err %.2f mm\n",
        mount.height_m, mount.pitch_deg, 1000 * r.median_error_m, 1000 * r.max_error_m,
        RadToDeg(AngleDifference(r.fitted.yaw_rad, r.truth.yaw_rad)),
        1000 * (r.fitted.x - r.truth.x), 1000 * (r.fitted.y - r.truth.y));
  }
}

}  // namespace
}  // namespace floornav::camera
