// The rendering benchmark's peers (sim_bench.cc) render what Render() renders on the
// benchmark's worlds and poses: the uniform-grid peer exactly what the brute-force peer renders
// (the grid only drops primitives no pixel of a tile can see), and both what the fast path
// renders up to the rounding of its different order of operations (RendererTest's bounds).
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "floornav/sim/renderer.h"
#include "floornav/sim/testing/bench_worlds.h"
#include "floornav/sim/world.h"

namespace floornav::sim {
namespace {

bool Identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() &&
         cv::countNonZero(cv::Mat(a != b).reshape(1)) == 0;
}

void ExpectIdentical(const RenderOutput& a, const RenderOutput& b) {
  EXPECT_TRUE(Identical(a.bgr, b.bgr));
  EXPECT_TRUE(Identical(a.labels, b.labels));
  EXPECT_TRUE(Identical(a.depth_m, b.depth_m));
  EXPECT_TRUE(Identical(a.floor_xy_m, b.floor_xy_m));
}

// At most one pixel in 10000 with another label or a colour more than 2 levels off.
void ExpectSameImage(const RenderOutput& ours, const RenderOutput& peer) {
  const int n = ours.labels.rows * ours.labels.cols;
  const int label_diff = cv::countNonZero(ours.labels != peer.labels);
  cv::Mat colour_diff;
  cv::absdiff(ours.bgr, peer.bgr, colour_diff);
  const int big_colour_diff = cv::countNonZero(colour_diff.reshape(1) > 2);
  EXPECT_LE(label_diff, n / 10000);
  EXPECT_LE(big_colour_diff, n / 10000);
}

TEST(RenderPeersTest, GridIndexPeerRendersTheBenchmarkFramesAsRenderDoes) {
  cv::setNumThreads(1);
  const Renderer office(MakeOfficeWorld(), SimCameraOptions{});
  for (const double t : {0.0, 0.1}) {
    const auto grid = office.RenderWithGridIndex({1.5, 7.5, 0.0}, t);
    ExpectSameImage(office.Render({1.5, 7.5, 0.0}, t), grid);
    ExpectIdentical(office.RenderBruteForce({1.5, 7.5, 0.0}, t), grid);
  }
  for (const int walls : {10, 100, 1000}) {
    SCOPED_TRACE(walls);
    const Renderer r(testing::FlatWalls(walls), SimCameraOptions{});
    const auto grid = r.RenderWithGridIndex({0, 0, 0.3}, 0.0);
    ExpectSameImage(r.Render({0, 0, 0.3}, 0.0), grid);
    if (walls <= 100) ExpectIdentical(r.RenderBruteForce({0, 0, 0.3}, 0.0), grid);
  }
}

}  // namespace
}  // namespace floornav::sim
