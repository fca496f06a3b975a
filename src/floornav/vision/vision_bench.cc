// Floor segmentation speed on one core (OpenCV's own threads off for every side). Each case
// has two peers with the same options: ".peer_stride4_boxfilter_float", the same stride grid
// with the moments from cv::boxFilter in float (internal/box_filter_peer.h, the fair one), and
// ".peer_per_pixel_double", SegmentReference (every quantity at every pixel, doubles: the old
// peer, doing 16x the moment work).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "floornav/core/image_io.h"
#include "floornav/core/testing/test_support.h"
#include "floornav/vision/floor_segmenter.h"
#include "floornav/vision/internal/box_filter_peer.h"

namespace floornav::vision {
namespace {

// A real corridor photo scaled to the size (a synthetic frame when the data is absent).
cv::Mat Frame(cv::Size size) {
  const auto path = testing::DataPath("vision/hospital-floor/images/floor7.png");
  cv::Mat frame;
  if (std::filesystem::exists(path)) {
    if (auto image = ReadColorImage(path.string())) {
      cv::resize(*image, frame, size, 0, 0, cv::INTER_LINEAR);
      return frame;
    }
  }
  frame.create(size, CV_8UC3);
  cv::randu(frame, cv::Scalar::all(90), cv::Scalar::all(110));
  frame(cv::Rect(0, 0, size.width, size.height / 2)).setTo(cv::Scalar(200, 180, 160));
  return frame;
}

void BM_Fast(benchmark::State& state, const char* profile, int width, int height) {
  cv::setNumThreads(1);
  const cv::Mat frame = Frame({width, height});
  SegmentationOptions o;
  o.profile = profile;
  FloorSegmenter segmenter(o);
  for (auto _ : state) {
    auto mask = segmenter.Segment(frame);
    benchmark::DoNotOptimize(mask);
  }
}

void BM_BoxFilterPeer(benchmark::State& state, const char* profile, int width, int height) {
  cv::setNumThreads(1);
  const cv::Mat frame = Frame({width, height});
  SegmentationOptions o;
  o.profile = profile;
  for (auto _ : state) {
    auto mask = internal::SegmentBoxFilterPeer(frame, o);
    benchmark::DoNotOptimize(mask);
  }
  state.SetLabel("stride-4 grid, cv::boxFilter moments in float");
}

void BM_Reference(benchmark::State& state, const char* profile, int width, int height) {
  cv::setNumThreads(1);
  const cv::Mat frame = Frame({width, height});
  SegmentationOptions o;
  o.profile = profile;
  for (auto _ : state) {
    auto mask = SegmentReference(frame, o);
    benchmark::DoNotOptimize(mask);
  }
  state.SetLabel("old peer: every pixel, moments in double");
}

// The learned profile (one thread): resize to the network input, forward pass, logits scaled
// back and thresholded; its peer runs the same network on the full frame (no resizing).
void BM_Learned(benchmark::State& state, int network_width, int network_height) {
  cv::setNumThreads(1);
  const cv::Mat frame = Frame({768, 512});
  SegmentationOptions o;
  o.profile = "learned";
  o.network_width_px = network_width;
  o.network_height_px = network_height;
  FloorSegmenter segmenter(o);
  for (auto _ : state) {
    auto mask = segmenter.Segment(frame);
    if (!mask) state.SkipWithError(mask.error().message.c_str());
    benchmark::DoNotOptimize(mask);
  }
}

BENCHMARK_CAPTURE(BM_Learned, l768, 192, 128)
    ->Name("segment_learned_768x512_network_at_192x128")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Learned, l768full, 768, 512)
    ->Name("segment_learned_768x512_network_at_768x512")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Fast, d768, "default", 768, 512)
    ->Name("segment_default_768x512")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BoxFilterPeer, d768, "default", 768, 512)
    ->Name("segment_default_768x512.peer_stride4_boxfilter_float")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Reference, d768, "default", 768, 512)
    ->Name("segment_default_768x512.peer_per_pixel_double")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Fast, d640, "default", 640, 480)
    ->Name("segment_default_640x480")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BoxFilterPeer, d640, "default", 640, 480)
    ->Name("segment_default_640x480.peer_stride4_boxfilter_float")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Reference, d640, "default", 640, 480)
    ->Name("segment_default_640x480.peer_per_pixel_double")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Fast, d1280, "default", 1280, 720)
    ->Name("segment_default_1280x720")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BoxFilterPeer, d1280, "default", 1280, 720)
    ->Name("segment_default_1280x720.peer_stride4_boxfilter_float")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Reference, d1280, "default", 1280, 720)
    ->Name("segment_default_1280x720.peer_per_pixel_double")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Fast, p768, "paper", 768, 512)
    ->Name("segment_paper_768x512")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BoxFilterPeer, p768, "paper", 768, 512)
    ->Name("segment_paper_768x512.peer_stride4_boxfilter_float")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Reference, p768, "paper", 768, 512)
    ->Name("segment_paper_768x512.peer_per_pixel_double")
    ->Unit(benchmark::kMillisecond);
// The paper profile at the other sizes (the fair peer only: the old one takes seconds there).
BENCHMARK_CAPTURE(BM_Fast, p640, "paper", 640, 480)
    ->Name("segment_paper_640x480")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BoxFilterPeer, p640, "paper", 640, 480)
    ->Name("segment_paper_640x480.peer_stride4_boxfilter_float")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Fast, p1280, "paper", 1280, 720)
    ->Name("segment_paper_1280x720")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BoxFilterPeer, p1280, "paper", 1280, 720)
    ->Name("segment_paper_1280x720.peer_stride4_boxfilter_float")
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace floornav::vision
