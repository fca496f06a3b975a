// The benchmark's box-filter peer (internal/box_filter_peer.h) computes the mask floornav's
// fast segmenter computes, on the benchmark's photo, profiles and sizes: the bench compares the
// same result. The two differ only by rounding (float box filter against exact integer sums),
// which may flip a pixel on a threshold.
#include "floornav/vision/internal/box_filter_peer.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "floornav/core/image_io.h"
#include "floornav/core/testing/test_support.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::vision {
namespace {

// At most this fraction of the pixels may differ (rounding on a threshold).
constexpr double kMaxDifferentFraction = 0.001;

double DifferentFraction(const cv::Mat& a, const cv::Mat& b) {
  return static_cast<double>(cv::countNonZero(a != b)) / static_cast<double>(a.total());
}

void ExpectSameMasks(const cv::Mat& frame, const std::string& profile) {
  SegmentationOptions o;
  o.profile = profile;
  FloorSegmenter segmenter(o);
  auto ours = segmenter.Segment(frame);
  auto peer = internal::SegmentBoxFilterPeer(frame, o);
  ASSERT_TRUE(ours) << ours.error().ToString();
  ASSERT_TRUE(peer) << peer.error().ToString();
  ASSERT_EQ(ours->size(), peer->size());
  const double different = DifferentFraction(*ours, *peer);
  std::printf("%s %dx%d: %.5f of the pixels differ, floor %.3f\n", profile.c_str(), frame.cols,
              frame.rows, different,
              static_cast<double>(cv::countNonZero(*ours)) / static_cast<double>(ours->total()));
  EXPECT_LE(different, kMaxDifferentFraction) << profile;
}

TEST(BoxFilterPeerTest, SameMaskAsFloornavOnTheBenchmarkPhoto) {
  const auto path = testing::DataPath("vision/hospital-floor/images/floor7.png");
  FLOORNAV_REQUIRE_DATA("vision/hospital-floor/images/floor7.png");
  auto image = ReadColorImage(path.string());
  ASSERT_TRUE(image);
  for (const cv::Size size : {cv::Size(768, 512), cv::Size(640, 480), cv::Size(1280, 720)}) {
    cv::Mat frame;
    cv::resize(*image, frame, size, 0, 0, cv::INTER_LINEAR);
    for (const char* profile : {"default", "paper"}) ExpectSameMasks(frame, profile);
  }
}

TEST(BoxFilterPeerTest, RefusesTheLearnedProfile) {
  SegmentationOptions o;
  o.profile = "learned";
  const cv::Mat frame(64, 96, CV_8UC3, cv::Scalar(100, 110, 120));
  auto peer = internal::SegmentBoxFilterPeer(frame, o);
  ASSERT_FALSE(peer);
  EXPECT_EQ(peer.error().code, ErrorCode::kUnsupported);
}

}  // namespace
}  // namespace floornav::vision
