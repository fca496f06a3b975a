// Mapping against the simulator's ground truth: perfect segmentation (the renderer's labels)
// isolates the mapping error from the vision error.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <opencv2/imgproc.hpp>
#include <random>

#include "floornav/core/testing/test_support.h"
#include "floornav/mapping/frame_integrator.h"
#include "floornav/mapping/map_image.h"
#include "floornav/mapping/testing/map_evaluation.h"
#include "floornav/mapping/vote_grid.h"
#include "floornav/sim/camera_model.h"
#include "floornav/sim/renderer.h"
#include "floornav/sim/tour.h"
#include "floornav/sim/world.h"

namespace floornav::mapping {
namespace {

constexpr double kRes = 0.05;

bool Sanitized() { return std::getenv("FLOORNAV_SANITIZED") != nullptr; }

cv::Mat FloorMask(const sim::RenderOutput& r) {
  cv::Mat mask;
  cv::compare(r.labels, cv::Scalar(sim::kLabelFloor), mask, cv::CMP_EQ);
  return mask;
}

// Marks the truth cells at each column's obstacle foot (from the labels: the floor point of the
// last floor pixel below the lowest obstacle pixel), within the integrator's range.
void MarkSeenFeet(const sim::RenderOutput& r, const Pose2& T_world_base, const OccupancyGrid& truth,
                  double max_range_m, std::vector<std::uint8_t>& seen) {
  const auto& g = truth.geometry();
  for (int u = 0; u < r.labels.cols; ++u) {
    for (int v = r.labels.rows - 1; v > 0; --v) {
      if (r.labels.at<std::uint8_t>(v, u) == sim::kLabelFloor) {
        if (r.labels.at<std::uint8_t>(v - 1, u) != sim::kLabelObstacle) continue;
        const cv::Vec2f xy = r.floor_xy_m.at<cv::Vec2f>(v, u);
        const Point2 p{xy[0], xy[1]};
        if (Distance(p, T_world_base.translation()) > max_range_m - 2 * kRes) break;
        const CellIndex c = g.CellAt(p);
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const CellIndex n{c.x + dx, c.y + dy};
            if (g.Contains(n) && truth.at(n) == CellState::kOccupied) {
              seen[static_cast<std::size_t>(n.y) * g.width + n.x] = 1;
            }
          }
        }
        break;
      }
      if (r.labels.at<std::uint8_t>(v, u) != sim::kLabelFloor) break;
    }
  }
}

using sim::MakeTour;

// Odometry with systematic errors: each step's travel is scaled and the heading drifts in
// proportion to the distance and the rotation (deterministic, like a miscalibrated base).
std::vector<Pose2> DriftedOdometry(const std::vector<Pose2>& truth, double scale_error,
                                   double yaw_per_m, double yaw_per_rad) {
  std::vector<Pose2> odo{truth.front()};
  for (std::size_t i = 1; i < truth.size(); ++i) {
    const Pose2 d = Inverse(truth[i - 1]) * truth[i];
    const double dist = std::hypot(d.x, d.y);
    Pose2 dd{d.x * (1 + scale_error), d.y * (1 + scale_error),
             d.yaw_rad * (1 + yaw_per_rad) + yaw_per_m * dist};
    odo.push_back(odo.back() * dd);
  }
  return odo;
}

// The simulator's default camera at half resolution (same field of view and mount): the
// mapping is the same, the rendering four times cheaper, which keeps tours in a few seconds.
sim::SimCameraOptions TestCamera() {
  sim::SimCameraOptions o;
  o.intrinsics.width_px = 384;
  o.intrinsics.height_px = 256;
  o.intrinsics.fx_px = o.intrinsics.fy_px = 300;
  o.intrinsics.cx_px = 191.5;
  o.intrinsics.cy_px = 127.5;
  return o;
}

struct TourResult {
  testing::MapScore score;
  VoteGridStats stats;
  int frames = 0;
};

// What the camera saw along a tour: the floor masks and the truth cells seen as feet.
struct TourFrames {
  std::vector<cv::Mat> masks;
  std::vector<std::uint8_t> seen;
  OccupancyGrid truth;
};

TourFrames RenderTour(const sim::World& world, const std::vector<Pose2>& true_poses, double dt_s) {
  const sim::SimCameraOptions cam_options = TestCamera();
  const sim::Renderer renderer(world, cam_options);
  TourFrames out;
  out.truth = sim::RasterizeWorld(world, kRes);
  out.seen.assign(out.truth.cells().size(), 0);
  for (std::size_t i = 0; i < true_poses.size(); ++i) {
    const sim::RenderOutput r = renderer.Render(true_poses[i], i * dt_s);
    MarkSeenFeet(r, true_poses[i], out.truth, FrameIntegratorOptions{}.max_range_m, out.seen);
    out.masks.push_back(FloorMask(r));
  }
  return out;
}

TourResult MapTour(const TourFrames& frames, const std::vector<Pose2>& true_poses,
                   const std::vector<Pose2>& map_poses, const std::string& name) {
  const FrameIntegrator integrator(sim::TrueFloorCamera(TestCamera()), {}, kRes);
  VoteGrid grid;
  for (std::size_t i = 0; i < frames.masks.size(); ++i) {
    auto stats = integrator.Integrate(frames.masks[i], map_poses[i], grid);
    EXPECT_TRUE(stats) << stats.error().message;
  }
  // FLOORNAV_MAPPING_DUMP=DIR writes the map and the truth as pictures (for docs and debugging).
  if (const char* dump = std::getenv("FLOORNAV_MAPPING_DUMP")) {
    MapDrawing d;
    d.true_trajectory = true_poses;
    if (map_poses != true_poses) d.estimated_trajectory = map_poses;
    d.robot = map_poses.back();
    EXPECT_TRUE(
        SaveMapImage(RenderVoteGridImage(grid, d), std::string(dump) + "/" + name + ".png"));
    EXPECT_TRUE(SaveMapImage(RenderMapImage(frames.truth, {}),
                             std::string(dump) + "/" + name + "-truth.png"));
    // Overlay on the truth lattice: truth obstacles red, map obstacles blue, both magenta,
    // map free light grey, seen truth cells yellow when the map missed them.
    const auto& g = frames.truth.geometry();
    cv::Mat overlay(g.height, g.width, CV_8UC3, cv::Scalar(90, 90, 90));
    for (int y = 0; y < g.height; ++y) {
      for (int x = 0; x < g.width; ++x) {
        const CellState m = grid.StateAt(g.CellCenter({x, y}));
        const bool t = frames.truth.at(x, y) == CellState::kOccupied;
        cv::Vec3b& px = overlay.at<cv::Vec3b>(g.height - 1 - y, x);
        if (m == CellState::kFree) px = {220, 220, 220};
        if (t && m == CellState::kOccupied)
          px = {255, 0, 255};
        else if (t)
          px = frames.seen[std::size_t(y) * g.width + x] ? cv::Vec3b{0, 255, 255}
                                                         : cv::Vec3b{0, 0, 255};
        else if (m == CellState::kOccupied)
          px = {255, 0, 0};
      }
    }
    cv::resize(overlay, overlay, {}, 3, 3, cv::INTER_NEAREST);
    EXPECT_TRUE(SaveMapImage(overlay, std::string(dump) + "/" + name + "-overlay.png"));
  }
  return {testing::ScoreMap(grid, frames.truth, frames.seen), grid.Stats(),
          int(frames.masks.size())};
}

std::vector<Pose2> OfficeTour() {
  return MakeTour(sim::OfficeTourWaypoints(), Sanitized() ? 0.8 : 0.4, Sanitized() ? 0.9 : 0.5);
}

class OfficeTourTest : public ::testing::Test {
 protected:
  // Rendered once for both tests (the rendering is the expensive part).
  static void SetUpTestSuite() {
    poses_ = new std::vector<Pose2>(OfficeTour());
    frames_ = new TourFrames(RenderTour(sim::MakeOfficeWorld(), *poses_, 0.2));
  }
  static void TearDownTestSuite() {
    delete poses_;
    delete frames_;
  }
  static std::vector<Pose2>* poses_;
  static TourFrames* frames_;
};
std::vector<Pose2>* OfficeTourTest::poses_ = nullptr;
TourFrames* OfficeTourTest::frames_ = nullptr;

TEST_F(OfficeTourTest, WithTruePosesTheMapMatchesGroundTruth) {
  const TourResult r = MapTour(*frames_, *poses_, *poses_, "office-truth");
  std::printf(
      "office, true poses, label masks: %d frames; %zu obstacle / %zu free cells; obstacle "
      "precision %.3f; recall of seen walls %.3f (%zu seen); free inside obstacles %.5f, on "
      "obstacle cells %.4f; %zu bytes, %.0f B/m2\n",
      r.frames, r.score.map_occupied, r.score.map_free, r.score.occupied_precision,
      r.score.seen_wall_recall, r.score.seen_walls, r.score.free_inside_obstacles,
      r.score.free_on_obstacles, r.stats.bytes_allocated, r.stats.bytes_per_mapped_m2);
  EXPECT_GE(r.score.occupied_precision, 0.9);
  EXPECT_GE(r.score.seen_wall_recall, 0.8);
  EXPECT_LE(r.score.free_inside_obstacles, 0.001);
  EXPECT_GT(r.score.map_free, 20000u);  // most of the office floor was seen
}

TEST_F(OfficeTourTest, WithDriftingOdometryTheMapDegrades) {
  // A miscalibrated base: 0.5 % distance error, 0.1 degree of heading per metre, 0.3 % of
  // every turn.
  const std::vector<Pose2> odo = DriftedOdometry(*poses_, 0.005, DegToRad(0.1), 0.003);
  const TourResult truth = MapTour(*frames_, *poses_, *poses_, "office-truth");
  const TourResult r = MapTour(*frames_, *poses_, odo, "office-odometry");
  std::printf(
      "office, drifting odometry (final error %.2f m, %.1f deg): obstacle precision %.3f; "
      "recall of seen walls %.3f; free inside obstacles %.5f\n",
      Distance(odo.back().translation(), poses_->back().translation()),
      RadToDeg(std::abs(AngleDifference(odo.back().yaw_rad, poses_->back().yaw_rad))),
      r.score.occupied_precision, r.score.seen_wall_recall, r.score.free_inside_obstacles);
  // What drift does (no threshold to meet): the same frames make a worse map.
  EXPECT_GT(r.score.map_occupied, 0u);
  EXPECT_LT(r.score.occupied_precision, truth.score.occupied_precision);
  EXPECT_GT(r.score.free_inside_obstacles, truth.score.free_inside_obstacles);
}

// Random free poses in a real building map used as a world.
TEST(MappingSimTest, RealBuildingMapAsWorldWithTruePoses) {
  FLOORNAV_REQUIRE_DATA("maps/nav2_turtlebot3_world/turtlebot3_world.yaml");
  auto world = sim::LoadWorld(
      floornav::testing::DataPath("maps/nav2_turtlebot3_world/turtlebot3_world.yaml").string());
  ASSERT_TRUE(world) << world.error().message;
  const OccupancyGrid truth = sim::RasterizeWorld(*world, kRes);
  // Inside the building only (the map's outside is unknown, which the world treats as open
  // floor up to its bounds): free cells connected to the start, at least 0.25 m from any
  // non-free cell.
  const auto& g = truth.geometry();
  std::vector<std::uint8_t> inside(truth.cells().size(), 0);
  {
    std::vector<CellIndex> stack{g.CellAt(world->start.translation())};
    while (!stack.empty()) {
      const CellIndex c = stack.back();
      stack.pop_back();
      if (!g.Contains(c) || truth.at(c) != CellState::kFree) continue;
      auto& mark = inside[static_cast<std::size_t>(c.y) * g.width + c.x];
      if (mark) continue;
      mark = 1;
      for (CellIndex d : {CellIndex{1, 0}, CellIndex{-1, 0}, CellIndex{0, 1}, CellIndex{0, -1}}) {
        stack.push_back({c.x + d.x, c.y + d.y});
      }
    }
  }
  std::vector<CellIndex> candidates;
  const int clear = 5;
  for (int y = clear; y < g.height - clear; y += 2) {
    for (int x = clear; x < g.width - clear; x += 2) {
      bool ok = inside[static_cast<std::size_t>(y) * g.width + x];
      for (int dy = -clear; dy <= clear && ok; ++dy) {
        for (int dx = -clear; dx <= clear && ok; ++dx) {
          ok = truth.at(x + dx, y + dy) == CellState::kFree;
        }
      }
      if (ok) candidates.push_back({x, y});
    }
  }
  ASSERT_GT(candidates.size(), 50u);
  std::mt19937 rng(5);
  std::vector<Pose2> poses;
  // All 80 frames under the sanitizers too: with 30 the precision is 0.84 (fewer votes).
  const int n = 80;
  for (int i = 0; i < n; ++i) {
    const CellIndex c = candidates[rng() % candidates.size()];
    const Point2 p = g.CellCenter(c);
    poses.push_back({p.x, p.y, std::uniform_real_distribution<double>(-kPi, kPi)(rng)});
  }
  const TourFrames frames = RenderTour(*world, poses, 0.2);
  const TourResult r = MapTour(frames, poses, poses, "turtlebot3");
  std::printf(
      "turtlebot3_world, true poses: %d frames; obstacle precision %.3f; recall of seen walls "
      "%.3f (%zu seen); free inside obstacles %.5f\n",
      r.frames, r.score.occupied_precision, r.score.seen_wall_recall, r.score.seen_walls,
      r.score.free_inside_obstacles);
  EXPECT_GE(r.score.occupied_precision, 0.9);
  EXPECT_GE(r.score.seen_wall_recall, 0.8);
  EXPECT_LE(r.score.free_inside_obstacles, 0.001);
}

// A corridor the robot looks down while a person crosses it, then walks away.
sim::World Corridor() {
  sim::World w;
  w.name = "corridor";
  sim::Wall south, north;
  south.points = {{-1, -1.0}, {8, -1.0}};
  north.points = {{-1, 1.0}, {8, 1.0}};
  w.walls = {south, north};
  sim::Person p;
  p.waypoints = {{2.5, -0.8}};
  w.people.push_back(p);
  w.bounds_min = {-2, -2};
  w.bounds_max = {9, 2};
  return w;
}

TEST(MappingSimTest, APersonCrossingLeavesNoPermanentObstacle) {
  const sim::World world = Corridor();
  const sim::SimCameraOptions cam_options = TestCamera();
  const sim::Renderer renderer(world, cam_options);
  const FrameIntegrator integrator(sim::TrueFloorCamera(cam_options), {}, kRes);
  VoteGrid grid;
  const Pose2 robot{0, 0, 0};
  auto frame = [&](Point2 person) {
    const auto r = renderer.Render(robot, 0, {person});
    ASSERT_TRUE(integrator.Integrate(FloorMask(r), robot, grid));
  };
  const Point2 away{50, 50};
  // The person crosses at x = 2.5 m, 0.1 m per frame (a walk at 10 frames/s is 1 m/s), in
  // front of a robot that has not seen the corridor yet: the person is an obstacle meanwhile.
  int occupied_while_crossing = 0;
  for (double y = -0.7; y <= 0.7; y += 0.1) {
    frame({2.5, y});
    for (double x = 2.2; x < 2.8; x += kRes) {
      occupied_while_crossing += grid.StateAt(Point2{x, y}) == CellState::kOccupied;
    }
  }
  EXPECT_GT(occupied_while_crossing, 0);
  // Then the corridor is empty again for a second.
  for (int k = 0; k < 10; ++k) frame(away);
  int left_over = 0;
  for (double x = 1.5; x < 2.8; x += kRes) {
    for (double y = -0.85; y <= 0.85; y += kRes) {
      if (Norm(Point2{x, y}) > 2.8) continue;  // in view: the map ends at 3 m
      left_over += grid.StateAt(Point2{x, y}) == CellState::kOccupied;
    }
    // Where the person walked is free again.
    EXPECT_EQ(grid.StateAt(Point2{x, 0.0}), CellState::kFree) << x;
  }
  EXPECT_EQ(left_over, 0);
  std::printf("person crossing: %d obstacle cells under the person while crossing\n",
              occupied_while_crossing);
}

TEST(MappingSimTest, ARemovedBoxFades) {
  sim::World with_box = Corridor();
  with_box.people.clear();
  sim::Box box;
  box.pose = {2.5, 0.0, 0.0};
  box.size_x_m = 0.4;
  box.size_y_m = 0.6;
  with_box.boxes.push_back(box);
  sim::World without_box = with_box;
  without_box.boxes.clear();
  const sim::SimCameraOptions cam_options = TestCamera();
  const FrameIntegrator integrator(sim::TrueFloorCamera(cam_options), {}, kRes);
  VoteGrid grid;
  const Pose2 robot{0, 0, 0};
  {
    const sim::Renderer renderer(with_box, cam_options);
    const cv::Mat mask = FloorMask(renderer.Render(robot, 0));
    for (int k = 0; k < 30; ++k) ASSERT_TRUE(integrator.Integrate(mask, robot, grid));
  }
  const Point2 box_front{2.5 - 0.2 + 0.01, 0.0};
  ASSERT_EQ(grid.StateAt(box_front), CellState::kOccupied);
  EXPECT_EQ(grid.StateAt(Point2{2.9, 0.0}), CellState::kUnknown);  // hidden behind the box
  const sim::Renderer renderer(without_box, cam_options);
  const cv::Mat mask = FloorMask(renderer.Render(robot, 0));
  int frames = 0;
  while (grid.StateAt(box_front) != CellState::kFree && frames < 100) {
    ASSERT_TRUE(integrator.Integrate(mask, robot, grid));
    ++frames;
  }
  EXPECT_EQ(grid.StateAt(box_front), CellState::kFree);
  EXPECT_LE(frames, 12);  // bounded by the clamp, however long the box stood there
  EXPECT_EQ(grid.StateAt(Point2{2.9, 0.0}), CellState::kFree);  // now seen
  std::printf("removed box: its front is free again after %d frames\n", frames);
}

}  // namespace
}  // namespace floornav::mapping
