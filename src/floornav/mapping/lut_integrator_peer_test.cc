// The benchmark's lookup-table peer (internal/lut_integrator_peer.h) votes what FrameIntegrator
// votes on the benchmark's camera, mask and poses: the same occupied cells, and the same free
// cells but on the rim of the visible floor (at the range, the image sides, the feet), where
// floornav asks which pixel sees a cell's centre and the peer which cell a pixel's centre falls
// in. Inside the rim (all 8 neighbours voted free by both) no cell differs.
#include "floornav/mapping/internal/lut_integrator_peer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "floornav/mapping/frame_integrator.h"
#include "floornav/mapping/testing/synthetic_camera.h"
#include "floornav/mapping/vote_grid.h"

namespace floornav::mapping {
namespace {

// At most this fraction of the cells voted free by either may differ (rim cells only).
constexpr double kMaxDifferentFreeFraction = 0.06;

struct Counts {
  int free_both = 0, free_one = 0, occupied_both = 0, occupied_one = 0;
  int free_one_inside = 0;  // voted free by one only, with every 8-neighbour free in both
};

Counts Compare(const VoteGrid& a, const VoteGrid& b) {
  auto free_in_both = [&](int x, int y) { return a.VoteAt({x, y}) > 0 && b.VoteAt({x, y}) > 0; };
  Counts n;
  for (int y = -150; y < 150; ++y) {
    for (int x = -150; x < 150; ++x) {
      const int va = a.VoteAt({x, y}), vb = b.VoteAt({x, y});
      const bool fa = va > 0, fb = vb > 0, oa = va < 0, ob = vb < 0;
      n.free_both += fa && fb;
      n.free_one += fa != fb;
      n.occupied_both += oa && ob;
      n.occupied_one += oa != ob;
      if (fa != fb) {
        bool inside = true;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            if ((dx || dy) && !free_in_both(x + dx, y + dy)) inside = false;
        n.free_one_inside += inside;
      }
    }
  }
  return n;
}

TEST(LutIntegratorPeerTest, VotesWhatFloornavVotesOnTheBenchmarkFrame) {
  // The benchmark's input (mapping_bench.cc): the simulator's camera, a room corner 3.5 m
  // ahead with a box, 4 m range, 5 cm cells.
  const auto cam = testing::MakePinholeFloorCamera(768, 512, 0.6, 0.4887, 600, 0.15);
  const cv::Mat mask = testing::MaskFromFloorPredicate(cam, [](Point2 p) {
    const bool box = p.x > 1.8 && p.x < 2.3 && p.y > 0.4 && p.y < 0.9;
    return p.x < 3.5 && std::abs(p.y) < 2.5 && !box;
  });
  FrameIntegratorOptions options;
  options.max_range_m = 4.0;
  const FrameIntegrator ours(cam, options, 0.05);
  const internal::LutIntegratorPeer peer(cam, options, 0.05);
  for (const double yaw : {0.01, 0.5, 1.3, -2.0}) {
    VoteGrid a, b;
    ASSERT_TRUE(ours.Integrate(mask, Pose2{1.0, 2.0, yaw}, a));
    peer.Integrate(mask, Pose2{1.0, 2.0, yaw}, b);
    const Counts n = Compare(a, b);
    std::printf("yaw %.2f: free %d + %d different (%d inside), occupied %d + %d different\n", yaw,
                n.free_both, n.free_one, n.free_one_inside, n.occupied_both, n.occupied_one);
    EXPECT_GT(n.free_both, 1000);
    EXPECT_GT(n.occupied_both, 50);
    EXPECT_EQ(n.occupied_one, 0) << "yaw " << yaw;
    EXPECT_EQ(n.free_one_inside, 0) << "yaw " << yaw;
    EXPECT_LE(n.free_one, kMaxDifferentFreeFraction * (n.free_both + n.free_one)) << "yaw " << yaw;
  }
}

}  // namespace
}  // namespace floornav::mapping
