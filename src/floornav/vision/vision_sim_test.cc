// Accuracy on simulated frames: the renderer's labels are the ground truth. Floor is
// kLabelFloor; obstacles and "beyond" (outside the world) both count as not floor.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "floornav/core/image_io.h"
#include "floornav/core/testing/test_support.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/sim/renderer.h"
#include "floornav/sim/world.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::vision {
namespace {

struct SimFrame {
  cv::Mat bgr;
  cv::Mat truth;  // 255 floor, 0 not floor
};

// `frames` office frames at random free poses (fixed seed; the first n of a longer list are
// the same frames), rendered once per test binary and shared by the tests.
const std::vector<SimFrame>& OfficeFrames(int frames) {
  static std::vector<SimFrame> cache;
  if (static_cast<int>(cache.size()) >= frames) return cache;
  cache.clear();
  auto world = sim::LoadWorld("office");
  EXPECT_TRUE(world.has_value());
  if (!world) return cache;
  const sim::Renderer renderer(*world, sim::SimCameraOptions{});
  const mapping::OccupancyGrid grid = sim::RasterizeWorld(*world, 0.1);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(world->bounds_min.x, world->bounds_max.x);
  std::uniform_real_distribution<double> uy(world->bounds_min.y, world->bounds_max.y);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI);
  while (static_cast<int>(cache.size()) < frames) {
    const Point2 p{ux(rng), uy(rng)};
    if (!grid.IsFreeAround(p, 0.35)) continue;
    const Pose2 pose{p.x, p.y, yaw(rng)};
    const sim::RenderOutput frame = renderer.Render(pose, 0.5 * static_cast<double>(cache.size()));
    cv::Mat truth = frame.labels == sim::kLabelFloor;
    if (cv::countNonZero(truth) < static_cast<int>(truth.total() / 20)) continue;  // facing a wall
    cache.push_back({frame.bgr, truth});
  }
  return cache;
}

struct SimScores {
  double mean_iou = 0.0;
  double mean_precision = 0.0;
  double mean_recall = 0.0;
  double fast_reference_agreement = 1.0;
};

SimScores ScoreOnOffice(const SegmentationOptions& options, int frames, bool with_reference) {
  const std::vector<SimFrame>& all = OfficeFrames(frames);
  if (static_cast<int>(all.size()) < frames) return {};
  FloorSegmenter segmenter(options);
  SimScores s;
  double agreement = 0.0;
  for (int n = 0; n < frames; ++n) {
    const SimFrame& frame = all[static_cast<std::size_t>(n)];
    auto mask = segmenter.Segment(frame.bgr);
    EXPECT_TRUE(mask.has_value());
    if (!mask) return {};
    const MaskScore score = ScoreMask(*mask, frame.truth);
    s.mean_iou += score.iou;
    s.mean_precision += score.precision;
    s.mean_recall += score.recall;
    if (with_reference) {
      auto reference = SegmentReference(frame.bgr, options);
      EXPECT_TRUE(reference.has_value());
      if (reference) agreement += MaskAgreement(*mask, *reference);
    }
  }
  s.mean_iou /= frames;
  s.mean_precision /= frames;
  s.mean_recall /= frames;
  if (with_reference) s.fast_reference_agreement = agreement / frames;
  return s;
}

bool Sanitized() { return std::getenv("FLOORNAV_SANITIZED") != nullptr; }

// The simulator target, for the mission's profile and the paper's: mean floor IoU
// >= 0.95 over 200 office frames at varied poses (measured 0.957 and 0.962; the first 20
// frames, used under the sanitizers, 0.973 and 0.97).
TEST(VisionSimTest, DefaultAndPaperProfilesFindTheFloorOnTwoHundredOfficeFrames) {
  for (const char* profile : {"default", "paper"}) {
    SegmentationOptions o;
    o.profile = profile;
    const SimScores s = ScoreOnOffice(o, Sanitized() ? 20 : 200, false);
    EXPECT_GE(s.mean_iou, 0.95) << profile;
  }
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

// Two legs of the office's north-west table, 1 m and 1.6 m ahead: 5 cm posts, about 40
// pixels wide, narrower than half the column scan's median window (10 % of the width). The
// obstacle pixels below the table top (the legs) must stay not floor; the plain median paints
// them over (measured: all of them floor).
TEST(VisionSimTest, TheColumnMedianKeepsThinTableLegs) {
  auto world = sim::LoadWorld("office");
  ASSERT_TRUE(world.has_value());
  const sim::Renderer renderer(*world, sim::SimCameraOptions{});
  const sim::RenderOutput frame = renderer.Render({3.95, 13.2, -0.81}, 0.0);
  // The legs: obstacle labels in the lower 80 % of the frame (the top's underside and the
  // walls behind lie above).
  const cv::Rect lower(0, frame.labels.rows / 5, frame.labels.cols, frame.labels.rows * 4 / 5);
  const cv::Mat legs = frame.labels(lower) == sim::kLabelObstacle;
  const int leg_pixels = cv::countNonZero(legs);
  ASSERT_GT(leg_pixels, 2000);
  auto floor_share_on_legs = [&](double max_fill_frac) {
    SegmentationOptions o;  // the default profile (column scan with its median)
    o.column_smooth_max_fill_frac = max_fill_frac;
    FloorSegmenter segmenter(o);
    auto mask = segmenter.Segment(frame.bgr);
    EXPECT_TRUE(mask.has_value());
    if (!mask) return 1.0;
    cv::Mat on_legs;
    cv::bitwise_and((*mask)(lower), legs, on_legs);
    return static_cast<double>(cv::countNonZero(on_legs)) / leg_pixels;
  };
  EXPECT_LT(floor_share_on_legs(SegmentationOptions{}.column_smooth_max_fill_frac), 0.1);
  EXPECT_GT(floor_share_on_legs(1.0), 0.5);  // the plain median
}

// The docs' per-profile table (not part of the suite: run with
// --gtest_also_run_disabled_tests --gtest_filter='*PerProfile*').
// Writes the 200 frames as images/simNNN.png and masks/simNNN.png under the directory named
// by FLOORNAV_VISION_SIM_DUMP (for `floornav segment --score-masks`; not part of the suite).
TEST(VisionSimTest, DISABLED_WriteOfficeFrames) {
  const char* dir = std::getenv("FLOORNAV_VISION_SIM_DUMP");
  ASSERT_NE(dir, nullptr);
  const auto& frames = OfficeFrames(200);
  std::filesystem::create_directories(std::filesystem::path(dir) / "images");
  std::filesystem::create_directories(std::filesystem::path(dir) / "masks");
  for (std::size_t i = 0; i < frames.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "sim%03zu.png", i);
    const auto base = std::filesystem::path(dir);
    cv::imwrite((base / "images" / name).string(), frames[i].bgr);
    cv::imwrite((base / "masks" / name).string(), frames[i].truth);
  }
}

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

// Sets one option from "key=value" through VisitFields (false: no such key).
struct OptionSetter {
  std::string key, value;
  bool found = false;
  void operator()(const char* name, std::string& field) {
    Set(name, [&] { field = value; });
  }
  void operator()(const char* name, bool& field) {
    Set(name, [&] { field = value == "true" || value == "1"; });
  }
  void operator()(const char* name, int& field) {
    Set(name, [&] { field = std::stoi(value); });
  }
  void operator()(const char* name, double& field) {
    Set(name, [&] { field = std::stod(value); });
  }
  template <class F>
  void Set(const char* name, F&& set) {
    if (key != name) return;
    set();
    found = true;
  }
};

// A tuning aid, not part of the suite: scores the options in FLOORNAV_VISION_OPTIONS
// ("profile=custom,edge_moment=0.1,...") on the real photos (all, odd-numbered tuning half,
// even-numbered held-out half) and on the 200 office frames, one line, plus the per-image
// IoU with FLOORNAV_VISION_VERBOSE set.
TEST(VisionSimTest, DISABLED_ScoreOptionsOnRealAndSimFrames) {
  SegmentationOptions o;
  if (const char* spec = std::getenv("FLOORNAV_VISION_OPTIONS")) {
    std::stringstream in(spec);
    std::string item;
    while (std::getline(in, item, ',')) {
      const auto eq = item.find('=');
      ASSERT_NE(eq, std::string::npos) << item;
      OptionSetter setter{item.substr(0, eq), item.substr(eq + 1)};
      VisitFields(o, setter);
      ASSERT_TRUE(setter.found) << item;
    }
  }
  ASSERT_TRUE(Validate(o).has_value());
  const bool verbose = std::getenv("FLOORNAV_VISION_VERBOSE") != nullptr;
  double sum[3] = {0, 0, 0}, real_precision = 0.0, real_recall = 0.0;
  int count[3] = {0, 0, 0};
  const auto dir = testing::DataPath("vision/hospital-floor");
  for (const auto& entry : std::filesystem::directory_iterator(dir / "images")) {
    const std::string stem = entry.path().stem().string();
    auto image = ReadColorImage(entry.path().string());
    auto truth = ReadGrayImage((dir / "masks" / (stem + ".png")).string());
    ASSERT_TRUE(image && truth) << stem;
    FloorSegmenter segmenter(o);
    auto mask = segmenter.Segment(*image);
    ASSERT_TRUE(mask.has_value());
    const MaskScore score = ScoreMask(*mask, *truth);
    const double iou = score.iou;
    real_precision += score.precision;
    real_recall += score.recall;
    const int number = std::atoi(stem.c_str() + stem.find_first_of("0123456789"));
    const int half = 1 + number % 2;  // 1: even (held out), 2: odd (tuning)
    for (int k : {0, half}) {
      sum[k] += iou;
      ++count[k];
    }
    if (verbose) std::printf("real %-12s %.3f\n", stem.c_str(), iou);
  }
  const auto& frames = OfficeFrames(200);
  FloorSegmenter segmenter(o);
  double sim = 0.0, precision = 0.0, recall = 0.0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    auto mask = segmenter.Segment(frames[i].bgr);
    ASSERT_TRUE(mask.has_value());
    const MaskScore score = ScoreMask(*mask, frames[i].truth);
    sim += score.iou;
    precision += score.precision;
    recall += score.recall;
    if (verbose)
      std::printf("sim %03zu %.3f %.3f %.3f\n", i, score.iou, score.precision, score.recall);
  }
  const double n = static_cast<double>(frames.size());
  std::printf(
      "real all %.4f (P %.3f R %.3f) tuning %.4f held-out %.4f | sim %.4f P %.3f R %.3f | %s\n",
      sum[0] / count[0], real_precision / count[0], real_recall / count[0], sum[2] / count[2],
      sum[1] / count[1], sim / n, precision / n, recall / n,
      std::getenv("FLOORNAV_VISION_OPTIONS") ? std::getenv("FLOORNAV_VISION_OPTIONS") : "");
}

}  // namespace
}  // namespace floornav::vision
