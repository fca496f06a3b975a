// The learned profile: the shipped model loads and scores as measured on the validation half of
// the hospital-floor photos (eval/splits.yaml); a missing or broken model is an error naming
// the file.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgproc.hpp>

#include "floornav/core/testing/test_support.h"
#include "floornav/vision/floor_segmenter.h"
#include "floornav/vision/photo_eval.h"

namespace floornav::vision {
namespace {

constexpr const char* kHospital = "vision/hospital-floor";

SegmentationOptions Learned() {
  SegmentationOptions o;
  o.profile = "learned";
  return o;
}

TEST(LearnedSegmenterTest, IsANamedProfile) {
  const auto names = ProfileNames();
  EXPECT_NE(std::find(names.begin(), names.end(), "learned"), names.end());
  auto resolved = ResolveProfile(Learned());
  ASSERT_TRUE(resolved.has_value());
  EXPECT_TRUE(resolved->network);
  SegmentationOptions d;
  d.network = true;
  EXPECT_FALSE(ResolveProfile(d)->network);  // "default" is the statistics
}

TEST(LearnedSegmenterTest, MaskHasTheFrameSizeAtAnySize) {
  for (const cv::Size size : {cv::Size(768, 512), cv::Size(640, 426), cv::Size(97, 61)}) {
    cv::Mat frame(size, CV_8UC3, cv::Scalar(60, 60, 60));
    frame.rowRange(0, size.height / 2).setTo(cv::Scalar(220, 220, 220));
    FloorSegmenter segmenter(Learned());
    auto mask = segmenter.Segment(frame);
    ASSERT_TRUE(mask.has_value()) << mask.error().message;
    EXPECT_EQ(mask->size(), size);
    EXPECT_EQ(mask->type(), CV_8UC1);
    auto reference = SegmentReference(frame, Learned());
    ASSERT_TRUE(reference.has_value());
    EXPECT_EQ(MaskAgreement(*mask, *reference), 1.0);
  }
}

TEST(LearnedSegmenterTest, MissingModelIsAnErrorNamingTheFile) {
  SegmentationOptions o = Learned();
  o.model_path = "/nonexistent/floor.onnx";
  FloorSegmenter segmenter(o);
  auto mask = segmenter.Segment(cv::Mat(64, 64, CV_8UC3, cv::Scalar::all(100)));
  ASSERT_FALSE(mask.has_value());
  EXPECT_EQ(mask.error().code, ErrorCode::kNotFound);
  EXPECT_NE(mask.error().message.find("/nonexistent/floor.onnx"), std::string::npos);
}

TEST(LearnedSegmenterTest, BrokenModelIsAnErrorNamingTheFile) {
  floornav::testing::TempDir dir;
  const std::string path = dir.File("broken.onnx");
  std::ofstream(path) << "not an onnx model";
  SegmentationOptions o = Learned();
  o.model_path = path;
  FloorSegmenter segmenter(o);
  auto mask = segmenter.Segment(cv::Mat(64, 64, CV_8UC3, cv::Scalar::all(100)));
  ASSERT_FALSE(mask.has_value());
  EXPECT_EQ(mask.error().code, ErrorCode::kParse);
  EXPECT_NE(mask.error().message.find(path), std::string::npos);
}

TEST(LearnedSegmenterTest, ValidatesNetworkOptions) {
  SegmentationOptions o = Learned();
  o.network_width_px = 100;
  EXPECT_FALSE(Validate(o).has_value());
  o = Learned();
  o.network_threshold = 1.0;
  EXPECT_FALSE(Validate(o).has_value());
}

// The shipped model's figures on the validation photos (docs/vision.md), less a margin under
// the 5-point drop that must fail.
TEST(LearnedSegmenterTest, ShippedModelScoresOnTheValidationPhotos) {
  FLOORNAV_REQUIRE_DATA(kHospital);
  auto numbers = HospitalFloorSplit(FLOORNAV_SPLITS_YAML, "validation");
  ASSERT_TRUE(numbers.has_value()) << numbers.error().message;
  auto photos = LoadHospitalPhotos(floornav::testing::DataPath(kHospital), *numbers);
  ASSERT_TRUE(photos.has_value()) << photos.error().message;
  auto f = ScoreProfile(Learned(), *photos);
  ASSERT_TRUE(f.has_value()) << f.error().message;
  EXPECT_EQ(f->images, 30);
  constexpr double kIou = 0.7745, kBottomPrecision = 0.8818;
  EXPECT_GT(f->all.iou, kIou - 0.04);
  EXPECT_LT(f->all.iou, kIou + 0.04);  // a changed model must update docs/vision.md too
  EXPECT_GT(f->bottom_third.precision, kBottomPrecision - 0.04);
}

}  // namespace
}  // namespace floornav::vision
