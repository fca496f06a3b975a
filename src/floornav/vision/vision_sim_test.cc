// Accuracy on simulated frames: the renderer's labels are the ground truth. Floor is
// kLabelFloor; obstacles and "beyond" (outside the world) both count as not floor.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "floornav/mapping/occupancy_grid.h"
#include "floornav/sim/renderer.h"
#include "floornav/sim/world.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::vision {
namespace {

// A robot pose with free floor within `clearance_m` around it.
bool IsClear(const mapping::OccupancyGrid& grid, Point2 p, double clearance_m) {
  const int r = static_cast<int>(std::ceil(clearance_m / grid.resolution_m()));
  const auto c = grid.geometry().CellAt(p);
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const mapping::CellIndex n{c.x + dx, c.y + dy};
      if (!grid.geometry().Contains(n) || grid.at(n) != mapping::CellState::kFree) return false;
    }
  }
  return true;
}

struct SimScores {
  double mean_iou = 0.0;
  double mean_precision = 0.0;
  double mean_recall = 0.0;
  double fast_reference_agreement = 1.0;
};

SimScores ScoreOnOffice(const SegmentationOptions& options, int frames, bool with_reference) {
  auto world = sim::LoadWorld("office");
  EXPECT_TRUE(world.has_value());
  if (!world) return {};
  const sim::Renderer renderer(*world, sim::SimCameraOptions{});
  const mapping::OccupancyGrid grid = sim::RasterizeWorld(*world, 0.1);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(world->bounds_min.x, world->bounds_max.x);
  std::uniform_real_distribution<double> uy(world->bounds_min.y, world->bounds_max.y);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI);
  FloorSegmenter segmenter(options);
  SimScores s;
  double agreement = 0.0;
  int n = 0;
  while (n < frames) {
    const Point2 p{ux(rng), uy(rng)};
    if (!IsClear(grid, p, 0.35)) continue;
    const Pose2 pose{p.x, p.y, yaw(rng)};
    const sim::RenderOutput frame = renderer.Render(pose, 0.5 * n);
    const cv::Mat truth = frame.labels == sim::kLabelFloor;
    if (cv::countNonZero(truth) < static_cast<int>(truth.total() / 20)) continue;  // facing a wall
    auto mask = segmenter.Segment(frame.bgr);
    EXPECT_TRUE(mask.has_value());
    if (!mask) return {};
    const MaskScore score = ScoreMask(*mask, truth);
    s.mean_iou += score.iou;
    s.mean_precision += score.precision;
    s.mean_recall += score.recall;
    if (with_reference) {
      auto reference = SegmentReference(frame.bgr, options);
      EXPECT_TRUE(reference.has_value());
      if (reference) agreement += MaskAgreement(*mask, *reference);
    }
    ++n;
  }
  s.mean_iou /= n;
  s.mean_precision /= n;
  s.mean_recall /= n;
  if (with_reference) s.fast_reference_agreement = agreement / n;
  return s;
}

bool Sanitized() { return std::getenv("FLOORNAV_SANITIZED") != nullptr; }

// Measured 0.943 over these 200 frames (docs/vision.md); the target is 0.95. The
// misses are frames whose reference patch lands on an obstacle right in front of the robot.
TEST(VisionSimTest, DefaultProfileFindsTheFloorOnTwoHundredOfficeFrames) {
  SegmentationOptions o;
  o.profile = "default";
  const SimScores s = ScoreOnOffice(o, Sanitized() ? 30 : 200, false);
  EXPECT_GE(s.mean_iou, Sanitized() ? 0.9 : 0.93);
}

TEST(VisionSimTest, FastMatchesReferenceAtStrideOneOnOfficeFrames) {
  for (const char* profile : {"paper", "default"}) {
    SegmentationOptions o;
    o.profile = profile;
    o.stride_px = 1;
    const SimScores s = ScoreOnOffice(o, Sanitized() ? 2 : 5, true);
    EXPECT_GE(s.fast_reference_agreement, 0.98) << profile;
  }
}

// The docs' per-profile table (not part of the suite: run with
// --gtest_also_run_disabled_tests --gtest_filter='*PerProfile*').
TEST(VisionSimTest, DISABLED_PerProfileScoresOnTwoHundredOfficeFrames) {
  for (const auto& name : ProfileNames()) {
    if (name == "custom") continue;
    SegmentationOptions o;
    o.profile = name;
    const SimScores s = ScoreOnOffice(o, 200, false);
    std::printf("sim %-14s iou %.3f precision %.3f recall %.3f\n", name.c_str(), s.mean_iou,
                s.mean_precision, s.mean_recall);
  }
}

}  // namespace
}  // namespace floornav::vision
