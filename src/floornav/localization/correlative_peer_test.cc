// The localization benchmark's peers (internal/correlative_peer.h) find floornav's result on
// the benchmark's inputs (testing/bench_inputs.h): the two-level search the best score of
// floornav's branch and bound, the whole-map peer the pose floornav's matcher finds; and the
// peers' search is exact (the best score of every pose) on random grids.
#include "floornav/localization/internal/correlative_peer.h"

#include <gtest/gtest.h>

#include <climits>
#include <random>

#include "floornav/core/testing/test_support.h"
#include "floornav/localization/internal/correlative.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/localization/testing/bench_inputs.h"
#include "floornav/mapping/map_io.h"

namespace floornav::localization {
namespace {

// Every pose scored: the two-level search must find the same best score.
int ExhaustiveBest(const internal::MaxPooledCorrelativeSearch& search,
                   const internal::PeerQuery& q) {
  int best = INT_MIN;
  for (double yaw : q.yaws)
    for (int ty = q.y0; ty <= q.y1; ++ty)
      for (int tx = q.x0; tx <= q.x1; ++tx) best = std::max(best, search.Score(q, yaw, tx, ty));
  return best;
}

TEST(CorrelativePeerTest, SearchFindsTheBestScoreOnRandomGrids) {
  std::mt19937 rng(3);
  const std::vector<std::vector<int>> block_sets = {{8}, {2, 4, 8}, {4, 16}};
  for (int trial = 0; trial < 6; ++trial) {
    const std::vector<int>& blocks = block_sets[trial % block_sets.size()];
    cv::Mat scores(40, 50, CV_16S);
    cv::randu(scores, -50, 100);
    internal::PeerQuery q;
    std::uniform_real_distribution<double> coord(-1.0, 1.0);
    for (int i = 0; i < 12; ++i) q.points.push_back({coord(rng), coord(rng)});
    for (int k = 0; k < 6; ++k) q.yaws.push_back(0.3 * k);
    q.x0 = 3;
    q.x1 = 44;
    q.y0 = 2;
    q.y1 = 30;
    const internal::MaxPooledCorrelativeSearch search(scores, 0.1, blocks);
    const auto best = search.Search(q);
    EXPECT_EQ(best.score, ExhaustiveBest(search, q)) << "trial " << trial;
    EXPECT_EQ(search.Score(q, best.yaw, best.tx, best.ty), best.score);
  }
}

class CorrelativePeerOnTheBenchmark : public ::testing::Test {
 protected:
  void SetUp() override {
    FLOORNAV_REQUIRE_DATA(testing::kBenchMap);
    auto map = mapping::LoadRosMap(::floornav::testing::DataPath(testing::kBenchMap).string());
    ASSERT_TRUE(map) << map.error().ToString();
    global_ = std::move(*map);
  }
  mapping::OccupancyGrid global_;
};

TEST_F(CorrelativePeerOnTheBenchmark, TwoLevelSearchFindsTheBranchAndBoundsBestScore) {
  const auto s = testing::MakeBenchSearch(global_);
  const auto ours =
      internal::SearchCorrelative(s.grids.walls, s.grids.free, s.grids.geometry, s.query);
  ASSERT_FALSE(ours.empty());
  const internal::MaxPooledCorrelativeSearch search(testing::WallScores(s.grids),
                                                    s.grids.geometry.resolution_m, {8});
  const auto peer = search.Search(testing::PeerQueryOf(s.query));
  EXPECT_EQ(peer.score, ours.front().score);
}

TEST_F(CorrelativePeerOnTheBenchmark, WholeMapPeerFindsTheMatchersPose) {
  const auto local = testing::BenchLocalMap(global_, 10.0);
  const MapMatcher matcher(global_, LocalizerOptions{});
  auto ours = matcher.Match(local);
  ASSERT_TRUE(ours) << ours.error().ToString();
  ASSERT_EQ(ours->status, LocalizationResult::kLocalized);
  const Pose2 peer = internal::MapCorrelativePeer(global_).Match(local);
  const Pose2& a = ours->T_global_local;
  std::printf("floornav (%.3f, %.3f, %.2f deg), peer (%.3f, %.3f, %.2f deg)\n", a.x, a.y,
              RadToDeg(a.yaw_rad), peer.x, peer.y, RadToDeg(peer.yaw_rad));
  // The peer's 0.1 m cells and 2 degree steps: within a cell and a step of floornav's pose.
  EXPECT_LT(Distance(peer.translation(), a.translation()), 0.15);
  EXPECT_LT(std::abs(RadToDeg(AngleDifference(peer.yaw_rad, a.yaw_rad))), 2.0);
}

}  // namespace
}  // namespace floornav::localization
