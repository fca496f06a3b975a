#include "floornav/vision/floor_segmenter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "floornav/core/config.h"
#include "floornav/core/image_io.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::vision {
namespace {

constexpr const char* kHospital = "vision/hospital-floor";

bool Sanitized() { return std::getenv("FLOORNAV_SANITIZED") != nullptr; }

// A synthetic corridor frame: a noisy grey-blue floor in the lower part, a beige wall above,
// a dark box standing on the floor. Returns the frame and its true floor mask.
struct Synthetic {
  cv::Mat bgr, truth;
};
Synthetic MakeSyntheticFrame(cv::Size size, std::uint32_t seed) {
  Synthetic s;
  s.bgr.create(size, CV_8UC3);
  s.truth.create(size, CV_8UC1);
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 3.0f);
  const int horizon = size.height * 2 / 5;
  const cv::Rect box(size.width / 5, size.height / 2, size.width / 6, size.height / 5);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      cv::Vec3f c;
      bool floor = false;
      if (box.contains({x, y})) {
        c = {40, 50, 60};
      } else if (y >= horizon) {
        c = {150, 140, 120};  // BGR: a light grey-blue floor
        floor = true;
      } else {
        c = {120, 190, 215};  // a beige wall
      }
      cv::Vec3b& p = s.bgr.at<cv::Vec3b>(y, x);
      for (int k = 0; k < 3; ++k) p[k] = cv::saturate_cast<uchar>(c[k] + noise(rng));
      s.truth.at<uchar>(y, x) = floor ? 255 : 0;
    }
  }
  return s;
}

SegmentationOptions Profile(const std::string& name) {
  SegmentationOptions o;
  o.profile = name;
  return o;
}

TEST(FloorSegmenterTest, MaskIsBinaryAndOfTheInputSize) {
  const auto frame = MakeSyntheticFrame({320, 240}, 1);
  for (const auto& name : ProfileNames()) {
    FloorSegmenter segmenter(Profile(name));
    auto mask = segmenter.Segment(frame.bgr);
    ASSERT_TRUE(mask.has_value()) << name << ": " << mask.error().message;
    EXPECT_EQ(mask->type(), CV_8UC1);
    EXPECT_EQ(mask->size(), frame.bgr.size());
    const int binary = cv::countNonZero(*mask == 0) + cv::countNonZero(*mask == 255);
    EXPECT_EQ(binary, static_cast<int>(mask->total())) << name;
  }
}

TEST(FloorSegmenterTest, EveryProfileFindsTheSyntheticFloorAndNotTheBox) {
  const auto frame = MakeSyntheticFrame({320, 240}, 2);
  for (const auto& name : ProfileNames()) {
    FloorSegmenter segmenter(Profile(name));
    auto mask = segmenter.Segment(frame.bgr);
    ASSERT_TRUE(mask.has_value());
    EXPECT_GT(ScoreMask(*mask, frame.truth).iou, 0.85) << name;
  }
}

// The texture-edge test blurs the wall's edge onto the floor below it; default's column scan
// climbs back through the floor-coloured part of that band (column_extend_px) without
// climbing the wall.
TEST(FloorSegmenterTest, EdgeBandRegrowthRecoversTheFloorAtTheWallBase) {
  const auto frame = MakeSyntheticFrame({320, 240}, 4);
  const int horizon = 240 * 2 / 5;
  auto with = ResolveProfile(Profile("default"));
  ASSERT_TRUE(with.has_value());
  with->profile = "custom";
  ASSERT_GT(with->column_extend_px, 0);
  SegmentationOptions without = *with;
  without.column_extend_px = 0;
  const auto band_floor = [&](const SegmentationOptions& o, int y0, int y1) {
    FloorSegmenter segmenter(o);
    auto mask = segmenter.Segment(frame.bgr);
    EXPECT_TRUE(mask.has_value());
    if (!mask) return 0.0;
    const cv::Mat band = (*mask)(cv::Rect(0, y0, mask->cols, y1 - y0));
    return static_cast<double>(cv::countNonZero(band)) / static_cast<double>(band.total());
  };
  // Rows 4-7 below the wall (full resolution; a box stands on the floor in 17 % of the
  // columns): lost to the edge test without the regrowth.
  EXPECT_GT(band_floor(*with, horizon + 4, horizon + 8), 0.7);
  EXPECT_LT(band_floor(without, horizon + 4, horizon + 8), 0.1);
  EXPECT_LT(band_floor(*with, 0, horizon - 2), 0.01);
}

TEST(FloorSegmenterTest, FastMatchesReferenceAtStrideOneOnSyntheticFrames) {
  for (const auto& name : {"paper", "connected", "model", "default"}) {
    SegmentationOptions o = Profile(name);
    o.stride_px = 1;
    for (std::uint32_t seed = 1; seed <= 3; ++seed) {
      const auto frame = MakeSyntheticFrame({200 + 40 * static_cast<int>(seed), 150}, seed);
      FloorSegmenter segmenter(o);
      auto fast = segmenter.Segment(frame.bgr);
      auto reference = SegmentReference(frame.bgr, o);
      ASSERT_TRUE(fast && reference);
      EXPECT_GE(MaskAgreement(*fast, *reference), 0.98) << name << " seed " << seed;
    }
  }
}

// The fast path for a factor of two (split, then 2x2 means per plane) must be exactly
// OpenCV's INTER_AREA: segmenting at downsample 2 equals segmenting the area-resized frame.
TEST(FloorSegmenterTest, DownsampleByTwoEqualsSegmentingTheAreaResizedFrame) {
  for (const auto& size : {cv::Size(320, 240), cv::Size(323, 239)}) {
    const auto frame = MakeSyntheticFrame(size, 5);
    SegmentationOptions halved = Profile("default");
    SegmentationOptions custom = *ResolveProfile(halved);
    custom.profile = "custom";
    custom.downsample = 1;
    cv::Mat small, expected;
    cv::resize(frame.bgr, small, {size.width / 2, size.height / 2}, 0, 0, cv::INTER_AREA);
    auto at_half = FloorSegmenter(custom).Segment(small);
    auto mask = FloorSegmenter(halved).Segment(frame.bgr);
    ASSERT_TRUE(at_half && mask);
    cv::resize(*at_half, expected, size, 0, 0, cv::INTER_NEAREST);
    EXPECT_EQ(MaskAgreement(*mask, expected), 1.0) << size;
  }
}

TEST(FloorSegmenterTest, FastMatchesReferenceAtStrideOneOnRealPhotos) {
  FLOORNAV_REQUIRE_DATA(kHospital);
  const int step = Sanitized() ? 32 : 8;
  for (const auto& name : {"paper", "default"}) {
    SegmentationOptions o = Profile(name);
    o.stride_px = 1;
    double sum = 0.0;
    int n = 0;
    for (int k = 1; k <= 65; k += step) {
      const std::string stem = "floor" + std::to_string(k);
      auto image =
          ReadColorImage(testing::DataPath(std::string(kHospital) + "/images/" + stem + ".png"));
      ASSERT_TRUE(image.has_value());
      FloorSegmenter segmenter(o);
      auto fast = segmenter.Segment(*image);
      auto reference = SegmentReference(*image, o);
      ASSERT_TRUE(fast && reference);
      const double agreement = MaskAgreement(*fast, *reference);
      EXPECT_GE(agreement, 0.98) << name << " " << stem;
      sum += agreement;
      ++n;
    }
    EXPECT_GE(sum / n, 0.99) << name;
  }
}

// Mean floor IoU over the 65 labelled photos (every 5th under the sanitizers).
double MeanIou(const std::string& profile, int step) {
  double sum = 0.0;
  int n = 0;
  for (int k = 1; k <= 65; k += step) {
    const std::string stem = "floor" + std::to_string(k);
    auto image =
        ReadColorImage(testing::DataPath(std::string(kHospital) + "/images/" + stem + ".png"));
    auto truth =
        ReadGrayImage(testing::DataPath(std::string(kHospital) + "/masks/" + stem + ".png"));
    if (!image || !truth) {
      ADD_FAILURE() << "cannot read " << stem;
      return 0.0;
    }
    FloorSegmenter segmenter(Profile(profile));
    auto mask = segmenter.Segment(*image);
    if (!mask) {
      ADD_FAILURE() << stem << ": " << mask.error().message;
      return 0.0;
    }
    sum += ScoreMask(*mask, *truth).iou;
    ++n;
  }
  return sum / n;
}

// Measured on all 65 photos (docs/vision.md): default 0.623 (0.583 on the held-out
// even-numbered half), paper 0.313. The baselines are "everything is floor" 0.26 and
// "bottom half is floor" 0.48.
TEST(FloorSegmenterTest, DefaultProfileBeatsTheBaselinesOnRealPhotos) {
  FLOORNAV_REQUIRE_DATA(kHospital);
  const double iou = MeanIou("default", Sanitized() ? 5 : 1);
  EXPECT_GE(iou, Sanitized() ? 0.48 : 0.58);
}

TEST(FloorSegmenterTest, PaperProfileKeepsItsMeasuredLevelOnRealPhotos) {
  FLOORNAV_REQUIRE_DATA(kHospital);
  const double iou = MeanIou("paper", Sanitized() ? 5 : 1);
  // The paper's method assumes a uniform floor; on these photos it stays near "all floor".
  EXPECT_GE(iou, Sanitized() ? 0.25 : 0.28);
  EXPECT_LT(iou, MeanIou("default", Sanitized() ? 5 : 1));
}

TEST(FloorSegmenterTest, ReusedSegmenterGivesTheSameMaskAndHandlesSizeChanges) {
  FloorSegmenter segmenter(Profile("default"));
  const auto a = MakeSyntheticFrame({320, 240}, 3);
  const auto b = MakeSyntheticFrame({200, 300}, 4);
  auto first = segmenter.Segment(a.bgr);
  auto other = segmenter.Segment(b.bgr);
  auto again = segmenter.Segment(a.bgr);
  ASSERT_TRUE(first && other && again);
  EXPECT_EQ(other->size(), b.bgr.size());
  EXPECT_EQ(cv::countNonZero(*first != *again), 0);
}

TEST(FloorSegmenterTest, ThreadsGiveTheSameMaskAsOneThread) {
  const auto frame = MakeSyntheticFrame({400, 300}, 5);
  SegmentationOptions o = Profile("paper");
  FloorSegmenter one(o);
  o.threads = 3;
  FloorSegmenter three(o);
  auto a = one.Segment(frame.bgr);
  auto b = three.Segment(frame.bgr);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(cv::countNonZero(*a != *b), 0);
}

TEST(FloorSegmenterTest, GrayscaleAlphaAnd16BitInputsAreConverted) {
  const auto frame = MakeSyntheticFrame({160, 120}, 6);
  cv::Mat gray, bgra, wide;
  cv::cvtColor(frame.bgr, gray, cv::COLOR_BGR2GRAY);
  cv::cvtColor(frame.bgr, bgra, cv::COLOR_BGR2BGRA);
  frame.bgr.convertTo(wide, CV_16UC3, 257.0);
  FloorSegmenter segmenter(Profile("default"));
  for (const cv::Mat* input : {&gray, &bgra, &wide}) {
    auto mask = segmenter.Segment(*input);
    ASSERT_TRUE(mask.has_value()) << mask.error().message;
    EXPECT_EQ(mask->size(), frame.bgr.size());
  }
  auto same = segmenter.Segment(bgra);
  auto direct = segmenter.Segment(frame.bgr);
  EXPECT_EQ(cv::countNonZero(*same != *direct), 0);
}

TEST(FloorSegmenterTest, EmptyFloatAndTinyImagesAreClearErrors) {
  FloorSegmenter segmenter(Profile("paper"));
  auto empty = segmenter.Segment(cv::Mat());
  ASSERT_FALSE(empty.has_value());
  EXPECT_EQ(empty.error().code, ErrorCode::kInvalidArgument);
  auto floating = segmenter.Segment(cv::Mat(50, 50, CV_32FC3, cv::Scalar(0.5, 0.5, 0.5)));
  ASSERT_FALSE(floating.has_value());
  auto tiny = segmenter.Segment(cv::Mat(4, 40, CV_8UC3, cv::Scalar(10, 20, 30)));
  ASSERT_FALSE(tiny.has_value());
  EXPECT_EQ(tiny.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(tiny.error().message.find("smaller than"), std::string::npos);
  auto tiny_reference = SegmentReference(cv::Mat(4, 40, CV_8UC3), Profile("paper"));
  EXPECT_FALSE(tiny_reference.has_value());
}

// A property of the statistical profiles (a uniform frame matches its reference patch); the
// learned profile has no reference patch and is scored on photos (learned_segmenter_test).
TEST(FloorSegmenterTest, UniformBlackAndSaturatedFramesAreAllFloor) {
  for (const double level : {0.0, 255.0, 128.0}) {
    const cv::Mat flat(120, 160, CV_8UC3, cv::Scalar::all(level));
    for (const auto& name : ProfileNames()) {
      if (name == "learned") continue;
      FloorSegmenter segmenter(Profile(name));
      auto mask = segmenter.Segment(flat);
      ASSERT_TRUE(mask.has_value()) << name;
      EXPECT_EQ(cv::countNonZero(*mask), static_cast<int>(mask->total()))
          << name << " level " << level;
      auto reference = SegmentReference(flat, Profile(name));
      ASSERT_TRUE(reference.has_value());
      EXPECT_EQ(cv::countNonZero(*reference), static_cast<int>(mask->total())) << name;
    }
  }
}

TEST(FloorSegmenterTest, SmallestAcceptedImageWorks) {
  SegmentationOptions o = Profile("paper");
  const cv::Mat frame = MakeSyntheticFrame({o.window_px, o.window_px}, 7).bgr;
  FloorSegmenter segmenter(o);
  auto mask = segmenter.Segment(frame);
  ASSERT_TRUE(mask.has_value()) << mask.error().message;
  EXPECT_EQ(mask->size(), frame.size());
}

TEST(SegmentationOptionsTest, ValidateRejectsBadValuesNamingTheField) {
  auto bad = [](auto change) {
    SegmentationOptions o;
    change(o);
    return Validate(o);
  };
  EXPECT_TRUE(Validate(SegmentationOptions{}).has_value());
  auto even = bad([](SegmentationOptions& o) { o.window_px = 8; });
  ASSERT_FALSE(even.has_value());
  EXPECT_NE(even.error().message.find("window_px"), std::string::npos);
  auto profile = bad([](SegmentationOptions& o) { o.profile = "magic"; });
  ASSERT_FALSE(profile.has_value());
  EXPECT_NE(profile.error().message.find("magic"), std::string::npos);
  EXPECT_FALSE(bad([](SegmentationOptions& o) { o.stride_px = 0; }).has_value());
  EXPECT_FALSE(bad([](SegmentationOptions& o) { o.patch_center_x_frac = 1.5; }).has_value());
  EXPECT_FALSE(bad([](SegmentationOptions& o) { o.patch_bottom_frac = 0.95; }).has_value());
  EXPECT_FALSE(bad([](SegmentationOptions& o) { o.a_lightness = -0.1; }).has_value());
  EXPECT_FALSE(bad([](SegmentationOptions& o) { o.b_hue_deg = std::nan(""); }).has_value());
  EXPECT_FALSE(bad([](SegmentationOptions& o) { o.threads = 0; }).has_value());
  EXPECT_FALSE(bad([](SegmentationOptions& o) { o.model_bins = 1; }).has_value());
  auto fill = bad([](SegmentationOptions& o) { o.column_smooth_max_fill_frac = 1.5; });
  ASSERT_FALSE(fill.has_value());
  EXPECT_NE(fill.error().message.find("column_smooth_max_fill_frac"), std::string::npos);
  EXPECT_FALSE(
      SegmentReference(cv::Mat(50, 50, CV_8UC3), SegmentationOptions{.profile = "x"}).has_value());
}

TEST(SegmentationOptionsTest, ConfigLoaderRejectsUnknownKeysAndBadValues) {
  auto node = config::ParseYaml("window_px: 9\nprofile: paper\n", "test");
  ASSERT_TRUE(node.has_value());
  auto o = config::DecodeYaml<SegmentationOptions>(*node, "test");
  ASSERT_TRUE(o.has_value());
  EXPECT_EQ(o->window_px, 9);
  auto typo = config::ParseYaml("windw_px: 9\n", "test");
  EXPECT_FALSE(config::DecodeYaml<SegmentationOptions>(*typo, "test").has_value());
  auto even = config::ParseYaml("window_px: 10\n", "test");
  EXPECT_FALSE(config::DecodeYaml<SegmentationOptions>(*even, "test").has_value());
}

TEST(SegmentationOptionsTest, PatchAtTheImageEdgeIsClippedAndStillWorks) {
  SegmentationOptions o = Profile("paper");
  o.patch_center_x_frac = 1.0;  // half the patch hangs outside: the inside half is used
  const auto frame = MakeSyntheticFrame({160, 120}, 8);
  FloorSegmenter segmenter(o);
  auto mask = segmenter.Segment(frame.bgr);
  ASSERT_TRUE(mask.has_value());
  EXPECT_GT(ScoreMask(*mask, frame.truth).iou, 0.9);
}

TEST(ScoreMaskTest, CountsTheFloorClass) {
  cv::Mat truth(10, 10, CV_8UC1, cv::Scalar(0));
  truth(cv::Rect(0, 5, 10, 5)).setTo(255);
  cv::Mat mask(10, 10, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(0, 4, 10, 6)).setTo(255);
  const MaskScore s = ScoreMask(mask, truth);
  EXPECT_DOUBLE_EQ(s.iou, 50.0 / 60.0);
  EXPECT_DOUBLE_EQ(s.precision, 50.0 / 60.0);
  EXPECT_DOUBLE_EQ(s.recall, 1.0);
  const cv::Mat none(10, 10, CV_8UC1, cv::Scalar(0));
  EXPECT_DOUBLE_EQ(ScoreMask(none, none).iou, 1.0);
  EXPECT_DOUBLE_EQ(ScoreMask(none, truth).precision, 1.0);
  EXPECT_DOUBLE_EQ(ScoreMask(none, truth).recall, 0.0);
  EXPECT_DOUBLE_EQ(MaskAgreement(mask, truth), 0.9);
}

TEST(FloorSegmenterTest, DebugImagesAreFilledWhenAsked) {
  SegmentationOptions o = Profile("default");
  o.keep_debug = true;
  const auto frame = MakeSyntheticFrame({160, 120}, 9);
  FloorSegmenter segmenter(o);
  ASSERT_TRUE(segmenter.Segment(frame.bgr).has_value());
  const DebugImages& d = segmenter.LastDebug();
  for (const cv::Mat* m :
       {&d.moment, &d.contrast, &d.threshold_l, &d.threshold_h, &d.raw_mask, &d.overlay}) {
    EXPECT_EQ(m->size(), frame.bgr.size());
  }
  EXPECT_EQ(d.overlay.type(), CV_8UC3);
  EXPECT_TRUE(std::isfinite(d.l_ref) && std::isfinite(d.h_ref_deg));
}

TEST(FloorSegmenterTest, TemporalModelCarriesTheReferenceAndResetForgetsIt) {
  SegmentationOptions o = Profile("temporal");
  o.keep_debug = true;
  const auto frame = MakeSyntheticFrame({160, 120}, 10);
  cv::Mat dark = frame.bgr * 0.5;
  FloorSegmenter segmenter(o);
  ASSERT_TRUE(segmenter.Segment(frame.bgr).has_value());
  const double bright_l = segmenter.LastDebug().l_ref;
  ASSERT_TRUE(segmenter.Segment(dark).has_value());
  const double blended_l = segmenter.LastDebug().l_ref;
  segmenter.Reset();
  ASSERT_TRUE(segmenter.Segment(dark).has_value());
  const double dark_l = segmenter.LastDebug().l_ref;
  EXPECT_LT(dark_l, blended_l);
  EXPECT_LT(blended_l, bright_l);
}

TEST(FloorReferenceTopRowTest, IsThePatchTopOrTheColourModelStripTop) {
  SegmentationOptions paper;
  paper.profile = "paper";  // full resolution, no colour model: the 10% patch, 51 rows
  EXPECT_DOUBLE_EQ(*FloorReferenceTopRow({768, 512}, *ResolveProfile(paper)), 461.0);
  // The default profile segments at half resolution with the colour model, whose floor strip
  // is the bottom quarter: 64 of 256 working rows.
  EXPECT_DOUBLE_EQ(*FloorReferenceTopRow({768, 512}, *ResolveProfile(SegmentationOptions{})),
                   384.0);
  EXPECT_FALSE(FloorReferenceTopRow({4, 4}, *ResolveProfile(paper)).has_value());
}

}  // namespace
}  // namespace floornav::vision
