#include "floornav/sim/renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "floornav/sim/camera_model.h"
#include "floornav/sim/world.h"

namespace floornav::sim {
namespace {

SimCameraOptions CleanCamera() {
  SimCameraOptions o;
  o.blur_sigma_px = 0;
  o.noise_sigma = 0;
  return o;
}

// An empty 20 m x 20 m floor (no walls) with one box, for geometry checks.
World OpenFloor() {
  World w;
  w.name = "open";
  w.bounds_min = {-10, -10};
  w.bounds_max = {10, 10};
  w.floor.texture = "plain";
  w.floor.texture_contrast = 0;
  return w;
}

std::uint8_t LabelAt(const RenderOutput& out, Point2 px) {
  const int u = static_cast<int>(std::lround(px.x)), v = static_cast<int>(std::lround(px.y));
  EXPECT_TRUE(u >= 0 && v >= 0 && u < out.labels.cols && v < out.labels.rows) << px;
  if (!(u >= 0 && v >= 0 && u < out.labels.cols && v < out.labels.rows)) return 255;
  return out.labels.at<std::uint8_t>(v, u);
}

bool Identical(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y) {
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

TEST(RendererTest, FloorPixelsSeeTheFloorPointTheTrueCameraPredicts) {
  for (const bool distorted : {false, true}) {
    SimCameraOptions cam = CleanCamera();
    if (distorted) cam.distortion = {-0.12, 0.03, 0.001, -0.0005, 0};
    const Renderer r(OpenFloor(), cam);
    const Pose2 T{1.0, -2.0, 0.7};
    const RenderOutput out = r.Render(T, 0.0);
    const Pose2 T_base_world = Inverse(T);
    double worst = 0;
    int n = 0;
    for (int v = 0; v < out.labels.rows; v += 7) {
      for (int u = 0; u < out.labels.cols; u += 7) {
        if (out.labels.at<std::uint8_t>(v, u) != kLabelFloor) continue;
        const cv::Vec2f xy = out.floor_xy_m.at<cv::Vec2f>(v, u);
        const Point2 p_base = T_base_world * Point2{xy[0], xy[1]};
        auto px = ProjectBaseToPixel(cam, {p_base.x, p_base.y, 0.0});
        ASSERT_TRUE(px.has_value());
        worst = std::max(worst, Distance(*px, Point2{double(u), double(v)}));
        if (!distorted) {
          auto px2 = camera::BaseToPixel(TrueFloorCamera(cam), p_base);
          ASSERT_TRUE(px2.has_value());
          worst = std::max(worst, Distance(*px2, Point2{double(u), double(v)}));
        }
        ++n;
      }
    }
    EXPECT_GT(n, 2000);
    EXPECT_LT(worst, 0.5) << (distorted ? "distorted" : "pinhole");
  }
}

TEST(RendererTest, FloorSquareAppearsWhereTheCameraModelPutsIt) {
  World w = OpenFloor();
  w.floor.color_rgb = {60, 60, 60};
  const Point2 target_base{2.0, 0.4};
  w.floor_squares.push_back({.pose = {target_base.x, target_base.y, 0.3}, .side_m = 0.03});
  SimCameraOptions cam = CleanCamera();
  const Renderer r(w, cam);
  const RenderOutput out = r.Render(Pose2{}, 0.0);
  cv::Mat gray;
  double sum = 0, su = 0, sv = 0;
  for (int v = 0; v < out.bgr.rows; ++v) {
    for (int u = 0; u < out.bgr.cols; ++u) {
      const double g = out.bgr.at<cv::Vec3b>(v, u)[1];
      const double excess = std::max(0.0, g - 80.0);
      sum += excess;
      su += excess * u;
      sv += excess * v;
    }
  }
  ASSERT_GT(sum, 0);
  auto predicted = camera::BaseToPixel(TrueFloorCamera(cam), target_base);
  ASSERT_TRUE(predicted.has_value());
  EXPECT_NEAR(su / sum, predicted->x, 0.5);
  EXPECT_NEAR(sv / sum, predicted->y, 0.5);
  // It is floor, not an obstacle.
  EXPECT_EQ(out.labels.at<std::uint8_t>(static_cast<int>(std::lround(predicted->y)),
                                        static_cast<int>(std::lround(predicted->x))),
            kLabelFloor);
}

// Pixel-centre convention: the renderer's ray of pixel (u, v) and TrueFloorCamera both put
// pixel centres at integer coordinates. Sub-pixel check: a large white square on a dark plain
// floor, no blur or noise; along each column (row) the anti-aliased coverage, summed in linear
// light across the edge, gives the edge position; the two fitted edges meet at the corner the
// true camera predicts for the square's corner.
TEST(RendererTest, FloorPatchCornerIsWhereTheTrueCameraProjectsItWithinAQuarterPixel) {
  World w = OpenFloor();
  w.floor.color_rgb = {60, 60, 60};
  // Centre (2.0, 0.5), side 0.6: near edge x = 1.7, right edge (smaller y) y = 0.2.
  w.floor_squares.push_back({.pose = {2.0, 0.5, 0.0}, .side_m = 0.6});
  const SimCameraOptions cam = CleanCamera();
  const RenderOutput out = Renderer(w, cam).Render(Pose2{}, 0.0);
  const camera::FloorCamera fc = TrueFloorCamera(cam);
  auto lin = [&](int v, int u) { return std::pow(out.bgr.at<cv::Vec3b>(v, u)[1] / 255.0, 2.2); };
  const auto corner = camera::BaseToPixel(fc, {1.7, 0.2});
  const auto far_corner = camera::BaseToPixel(fc, {1.7, 0.8});
  const auto side_far = camera::BaseToPixel(fc, {2.3, 0.2});
  ASSERT_TRUE(corner && far_corner && side_far);
  // Edge position along a line of pixels: p0 - 0.5 + sum of coverage from p0 (inside the
  // square) outwards, coverage normalised by the plateaus on either side.
  auto edge_along = [&](auto value, int p0, int p1) {
    const double inside = value(p0 - 2), outside = value(p1 + 2);
    double sum = 0;
    for (int p = p0; p <= p1; ++p) sum += (value(p) - outside) / (inside - outside);
    return p0 - 0.5 + sum;
  };
  // Near edge: per column u, v increases away from the square (towards the robot).
  std::vector<cv::Point2d> near_pts, side_pts;
  const int v_edge = static_cast<int>(std::lround(corner->y));
  for (int u = static_cast<int>(corner->x) - 60; u < static_cast<int>(corner->x) - 8; u += 4) {
    near_pts.emplace_back(u, edge_along([&](int v) { return lin(v, u); }, v_edge - 4, v_edge + 4));
  }
  // Right edge: per row v, u increases away from the square (to the right).
  for (int v = v_edge - 40; v < v_edge - 8; v += 3) {
    const double t = (v - corner->y) / (side_far->y - corner->y);
    const int u_edge = static_cast<int>(std::lround(corner->x + t * (side_far->x - corner->x)));
    side_pts.emplace_back(edge_along([&](int u) { return lin(v, u); }, u_edge - 4, u_edge + 4), v);
  }
  // Fit v = a + b u (near edge) and u = c + d v (side edge), intersect.
  auto fit = [](const std::vector<cv::Point2d>& pts, bool v_of_u) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (const auto& p : pts) {
      const double x = v_of_u ? p.x : p.y, y = v_of_u ? p.y : p.x;
      sx += x;
      sy += y;
      sxx += x * x;
      sxy += x * y;
    }
    const double n = static_cast<double>(pts.size());
    const double b = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    return std::pair{(sy - b * sx) / n, b};
  };
  const auto [a, b] = fit(near_pts, true);
  const auto [c, d] = fit(side_pts, false);
  // u = c + d (a + b u)  ->  u = (c + d a) / (1 - d b)
  const double u_meas = (c + d * a) / (1 - d * b), v_meas = a + b * u_meas;
  EXPECT_NEAR(u_meas, corner->x, 0.25);
  EXPECT_NEAR(v_meas, corner->y, 0.25);
  // Every edge sample lies on the predicted edge, too.
  for (const auto& p : near_pts) {
    const double t = (p.x - corner->x) / (far_corner->x - corner->x);
    EXPECT_NEAR(p.y, corner->y + t * (far_corner->y - corner->y), 0.25) << p;
  }
  for (const auto& p : side_pts) {
    const double t = (p.y - corner->y) / (side_far->y - corner->y);
    EXPECT_NEAR(p.x, corner->x + t * (side_far->x - corner->x), 0.25) << p;
  }
}

TEST(RendererTest, BoxBaseEdgeIsWhereTheModelSays) {
  World w = OpenFloor();
  Box b;
  b.pose = {3.0, 0.0, 0.0};
  b.size_x_m = 1.0;
  b.size_y_m = 2.0;
  b.height_m = 0.3;
  w.boxes.push_back(b);
  const SimCameraOptions cam = CleanCamera();
  const Renderer r(w, cam);
  const RenderOutput out = r.Render(Pose2{}, 0.0);
  const camera::FloorCamera fc = TrueFloorCamera(cam);
  // The front base edge x = 2.5: for several floor points on it, the pixel just below is floor
  // and the pixel just above is obstacle.
  for (double y : {-0.6, -0.2, 0.0, 0.3, 0.7}) {
    auto px = camera::BaseToPixel(fc, {2.5, y});
    ASSERT_TRUE(px.has_value());
    const int u = static_cast<int>(std::lround(px->x));
    const int v_edge = static_cast<int>(std::floor(px->y));
    EXPECT_EQ(out.labels.at<std::uint8_t>(v_edge + 2, u), kLabelFloor) << y;
    EXPECT_EQ(out.labels.at<std::uint8_t>(v_edge - 1, u), kLabelObstacle) << y;
    // The lowest obstacle pixel of the column is within a pixel of the prediction.
    int lowest = -1;
    for (int v = out.labels.rows - 1; v >= 0; --v) {
      if (out.labels.at<std::uint8_t>(v, u) == kLabelObstacle) {
        lowest = v;
        break;
      }
    }
    EXPECT_NEAR(lowest, px->y, 1.0) << y;
    // Depth of the obstacle pixel matches the box's front face.
    const float depth = out.depth_m.at<float>(lowest, u);
    EXPECT_GT(depth, 2.0f);
    EXPECT_LT(depth, 3.0f);
  }
  // The box is lower than the camera: its top face shows above its front face, and the floor
  // behind it above the top's back edge.
  auto top_front = ProjectBaseToPixel(cam, {2.5, 0.0, 0.3});
  auto top_back = ProjectBaseToPixel(cam, {3.5, 0.0, 0.3});
  ASSERT_TRUE(top_front && top_back);
  EXPECT_EQ(LabelAt(out, *top_front + Point2{0, 2}), kLabelObstacle);
  EXPECT_EQ(LabelAt(out, *top_front - Point2{0, 2}), kLabelObstacle);
  EXPECT_EQ(LabelAt(out, *top_back - Point2{0, 2}), kLabelFloor);
}

TEST(RendererTest, TableTopIsObstacleAndFloorIsVisibleBetweenItsLegs) {
  World w = OpenFloor();
  Table t;
  t.pose = {2.2, 0.0, kPi / 2};
  w.tables.push_back(t);
  SimCameraOptions cam = CleanCamera();
  cam.mount.height_m = 0.4;  // below the table top
  cam.mount.pitch_rad = 0.1;
  const Renderer r(w, cam);
  const RenderOutput out = r.Render(Pose2{}, 0.0);
  // The floor under the table centre is visible (label floor) ...
  auto under = ProjectBaseToPixel(cam, {2.2, 0.0, 0.0});
  ASSERT_TRUE(under.has_value());
  EXPECT_EQ(LabelAt(out, *under), kLabelFloor);
  // ... and the top's front edge is an obstacle.
  auto edge = ProjectBaseToPixel(cam, {2.2 - t.size_y_m / 2 + 0.01, 0.0, t.height_m - 0.02});
  ASSERT_TRUE(edge.has_value());
  EXPECT_EQ(LabelAt(out, *edge), kLabelObstacle);
}

// The fast path (spatial index, per-tile culling, root-free highlights) against the
// straightforward reference (every primitive and light for every pixel): the same labels but
// for a tiny fraction of pixels, the same depth there, colours within a level or two.
void ExpectFastMatchesReference(const Renderer& r, const Pose2& p, double time_s) {
  const RenderOutput a = r.Render(p, time_s);
  const RenderOutput b = r.RenderBruteForce(p, time_s);
  const int n = a.labels.rows * a.labels.cols;
  int label_diff = 0, depth_diff = 0, floor_xy_diff = 0, big_colour_diff = 0;
  double colour_diff_sum = 0;
  for (int v = 0; v < a.labels.rows; ++v) {
    for (int u = 0; u < a.labels.cols; ++u) {
      if (a.labels.at<std::uint8_t>(v, u) != b.labels.at<std::uint8_t>(v, u)) {
        ++label_diff;
        continue;
      }
      const float da = a.depth_m.at<float>(v, u), db = b.depth_m.at<float>(v, u);
      if (std::abs(da - db) > 1e-4f * (1 + db)) ++depth_diff;
      const cv::Vec2f fa = a.floor_xy_m.at<cv::Vec2f>(v, u), fb = b.floor_xy_m.at<cv::Vec2f>(v, u);
      if (cv::norm(fa - fb) > 1e-4) ++floor_xy_diff;  // 0.1 mm
      const cv::Vec3b ca = a.bgr.at<cv::Vec3b>(v, u), cb = b.bgr.at<cv::Vec3b>(v, u);
      for (int c = 0; c < 3; ++c) {
        const int d = std::abs(int(ca[c]) - int(cb[c]));
        colour_diff_sum += d;
        if (d > 2) ++big_colour_diff;
      }
    }
  }
  EXPECT_LE(label_diff, n / 10000) << p;
  // Rays are computed in a different order (a few ulps): grazing hits may move a little.
  EXPECT_LE(depth_diff, n / 10000) << p;
  EXPECT_EQ(floor_xy_diff, 0) << p;
  EXPECT_LE(big_colour_diff, n / 10000) << p;
  EXPECT_LT(colour_diff_sum / (3.0 * n), 0.05) << p;
}

TEST(RendererTest, FastPathMatchesTheStraightforwardReferenceInTheOffice) {
  const Renderer r(MakeOfficeWorld(), CleanCamera());
  for (const Pose2& p : {Pose2{1.5, 7.5, 0.0}, Pose2{8.0, 7.2, 2.0}, Pose2{4.45, 5.5, 1.57},
                         Pose2{3.0, 11.0, 0.3}, Pose2{16.0, 2.0, -2.5}, Pose2{12.0, 7.5, kPi}}) {
    ExpectFastMatchesReference(r, p, 3.0);
  }
}

TEST(RendererTest, FastPathMatchesTheReferenceWithTablesSquaresGlossAndDistortion) {
  World w = MakeOfficeWorld();
  w.floor = Material{};
  w.floor.texture = "tiles";
  w.floor.gloss = 0.6;
  w.floor_squares.push_back({.pose = {3.5, 7.3, 0.4}, .side_m = 0.21});
  w.floor_squares.push_back({.pose = {2.6, 7.9, -0.2}, .side_m = 0.3});
  SimCameraOptions cam = CleanCamera();
  cam.distortion = {-0.12, 0.03, 0.001, -0.0005, 0};
  const Renderer r(w, cam);
  for (const Pose2& p : {Pose2{1.5, 7.5, 0.0}, Pose2{2.5, 12.0, 0.0}, Pose2{15.0, 9.0, -1.57}}) {
    ExpectFastMatchesReference(r, p, 7.0);
  }
}

TEST(RendererTest, SameSeedGivesBitIdenticalFramesAndOtherSeedsDiffer) {
  SimCameraOptions cam;  // noise and blur on
  const World w = MakeOfficeWorld();
  const Pose2 p{5.0, 7.5, 0.2};
  const RenderOutput a = Renderer(w, cam).Render(p, 1.0);
  const RenderOutput b = Renderer(w, cam).Render(p, 1.0);
  EXPECT_TRUE(Identical(a.bgr, b.bgr));
  EXPECT_TRUE(Identical(a.labels, b.labels));
  cam.seed = 2;
  const RenderOutput c = Renderer(w, cam).Render(p, 1.0);
  EXPECT_FALSE(Identical(a.bgr, c.bgr));
  EXPECT_TRUE(Identical(a.labels, c.labels));
}

TEST(RendererTest, FramesTheCallerHoldsAreNotOverwrittenByLaterFrames) {
  const Renderer r(MakeOfficeWorld(), SimCameraOptions{});
  const RenderOutput a = r.Render({1.5, 7.5, 0.0}, 0.0);
  const RenderOutput a_copy{a.bgr.clone(), a.labels.clone(), a.depth_m.clone(),
                            a.floor_xy_m.clone()};
  for (int i = 0; i < 3; ++i) {
    const RenderOutput b = r.Render({8.0, 7.2, 2.0 + i}, 1.0 + i);  // buffers reused after this
    EXPECT_FALSE(Identical(a.bgr, b.bgr));
  }
  EXPECT_TRUE(Identical(a.bgr, a_copy.bgr));
  EXPECT_TRUE(Identical(a.labels, a_copy.labels));
  EXPECT_TRUE(Identical(a.depth_m, a_copy.depth_m));
  EXPECT_TRUE(Identical(a.floor_xy_m, a_copy.floor_xy_m));
}

TEST(RendererTest, PersonWalksAndIsAnObstacle) {
  const World w = MakeOfficeWorld();
  const Person& person = w.people[0];
  const Point2 p0 = PersonPositionAt(person, 0.0), p1 = PersonPositionAt(person, 2.0);
  EXPECT_NEAR(Distance(p0, p1), person.speed_mps * 2.0, 1e-6);  // on one straight leg
  // Look at the person from 3 m away.
  const Pose2 robot{p0.x - 3.0, p0.y, 0.0};
  const SimCameraOptions cam = CleanCamera();
  const RenderOutput out = Renderer(w, cam).Render(robot, 0.0);
  const Pose2 T_base_world = Inverse(robot);
  const Point2 front_base = T_base_world * (p0 - Point2{person.radius_m, 0.0});
  auto px = ProjectBaseToPixel(cam, {front_base.x, front_base.y, 0.3});
  ASSERT_TRUE(px.has_value());
  EXPECT_EQ(LabelAt(out, *px), kLabelObstacle);
}

TEST(RendererTest, BeyondTheWorldBoundsIsLabelledBeyondWithZeroDepth) {
  World w = OpenFloor();
  w.bounds_max = {3, 10};
  const RenderOutput out = Renderer(w, CleanCamera()).Render(Pose2{}, 0.0);
  // The top centre looks past x = 3 m.
  EXPECT_EQ(out.labels.at<std::uint8_t>(0, 384), kLabelBeyond);
  EXPECT_EQ(out.depth_m.at<float>(0, 384), 0.0f);
  EXPECT_EQ(out.labels.at<std::uint8_t>(500, 384), kLabelFloor);
}

TEST(CameraModelTest, TrueFloorCameraMatchesThePinholeAndSeesFloorFromHalfAMetre) {
  const SimCameraOptions cam;
  const camera::FloorCamera fc = TrueFloorCamera(cam);
  EXPECT_EQ(fc.width_px, 768);
  EXPECT_EQ(fc.height_px, 512);
  for (Point2 p : {Point2{1.0, 0.0}, Point2{2.0, 0.5}, Point2{4.0, -1.0}}) {
    auto a = camera::BaseToPixel(fc, p);
    auto b = ProjectBaseToPixel(cam, {p.x, p.y, 0.0});
    ASSERT_TRUE(a && b);
    EXPECT_LT(Distance(*a, *b), 1e-9);
    auto back = camera::PixelToBase(fc, *a);
    ASSERT_TRUE(back.has_value());
    EXPECT_LT(Distance(*back, p), 1e-9);
  }
  auto near = camera::PixelToBase(fc, {383.5, 511});
  auto far = camera::PixelToBase(fc, {383.5, 0});
  ASSERT_TRUE(near && far);
  EXPECT_GT(near->x, 0.45);
  EXPECT_LT(near->x, 0.8);
  EXPECT_GT(far->x, 4.0);
}

}  // namespace
}  // namespace floornav::sim
