#include "floornav/planning/internal/lattice.h"

#include <gtest/gtest.h>

#include <random>
#include <set>

#include "floornav/planning/testing_reference.h"

namespace floornav::planning::internal {
namespace {

struct RandomGrid {
  int w, h;
  std::vector<std::uint8_t> cells;
  CellView view() const { return CellView(cells.data(), w, h, static_cast<std::size_t>(w)); }
  testing::BlockedFn fn() const {
    return [this](int x, int y) { return view().Blocked(x, y); };
  }
};

RandomGrid MakeGrid(std::mt19937& rng, int w, int h, double density) {
  RandomGrid g{w, h, std::vector<std::uint8_t>(static_cast<std::size_t>(w) * h)};
  std::bernoulli_distribution blocked(density);
  for (auto& c : g.cells) c = blocked(rng) ? 1 : 0;
  return g;
}

std::vector<std::uint8_t> Codes(const RandomGrid& g) {
  std::vector<std::uint8_t> codes(static_cast<std::size_t>(g.w + 1) * (g.h + 1));
  for (int y = 0; y <= g.h; ++y) {
    for (int x = 0; x <= g.w; ++x) codes[y * (g.w + 1) + x] = CornerCode(g.view(), x, y);
  }
  return codes;
}

TEST(LatticeTest, SegmentVisibleMatchesBruteForceOnLatticeEndpoints) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 60; ++trial) {
    const RandomGrid g = MakeGrid(rng, 13, 11, trial % 3 == 0 ? 0.15 : 0.35);
    std::uniform_int_distribution<int> ux(0, g.w), uy(0, g.h);
    for (int q = 0; q < 200; ++q) {
      const Point2 a{double(ux(rng)), double(uy(rng))}, b{double(ux(rng)), double(uy(rng))};
      if (a == b) continue;
      ASSERT_EQ(SegmentVisible(g.view(), a, b), testing::ReferenceVisible(g.fn(), a, b))
          << "trial " << trial << " " << a << " -> " << b;
    }
  }
}

TEST(LatticeTest, SegmentVisibleMatchesBruteForceOnRealEndpoints) {
  std::mt19937 rng(8);
  for (int trial = 0; trial < 40; ++trial) {
    const RandomGrid g = MakeGrid(rng, 12, 12, 0.25);
    std::uniform_real_distribution<double> ux(0, g.w), uy(0, g.h);
    for (int q = 0; q < 200; ++q) {
      const Point2 a{ux(rng), uy(rng)}, b{ux(rng), uy(rng)};
      ASSERT_EQ(SegmentVisible(g.view(), a, b), testing::ReferenceVisible(g.fn(), a, b))
          << "trial " << trial << " " << a << " -> " << b;
    }
  }
}

TEST(LatticeTest, ScanFindsExactlyTheVisibleCorners) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 60; ++trial) {
    const RandomGrid g = MakeGrid(rng, 14, 12, trial % 2 ? 0.2 : 0.4);
    const auto codes = Codes(g);
    for (int oy = 0; oy <= g.h; ++oy) {
      for (int ox = 0; ox <= g.w; ++ox) {
        std::set<std::pair<int, int>> found;
        ScanVisible(
            g.view(), codes, ox, oy, kAllDirections,
            [&](int x, int y) {
              EXPECT_TRUE(found.insert({x, y}).second) << "reported twice";
            },
            nullptr);
        for (int y = 0; y <= g.h; ++y) {
          for (int x = 0; x <= g.w; ++x) {
            if (!codes[y * (g.w + 1) + x] || (x == ox && y == oy)) continue;
            const bool visible =
                testing::ReferenceVisible(g.fn(), {double(ox), double(oy)}, {double(x), double(y)});
            ASSERT_EQ(found.count({x, y}) == 1, visible)
                << "trial " << trial << " from (" << ox << "," << oy << ") to (" << x << "," << y
                << ")";
          }
        }
      }
    }
  }
}

TEST(LatticeTest, CornerCodeMarksOnlySingleBlockedCorners) {
  std::vector<std::uint8_t> cells{0, 0, 0,  //
                                  0, 1, 0,  //
                                  0, 0, 0};
  const CellView view(cells.data(), 3, 3, 3);
  EXPECT_EQ(CornerCode(view, 1, 1), 4);  // blocked cell up-right
  EXPECT_EQ(CornerCode(view, 2, 2), 1);  // blocked cell down-left
  EXPECT_EQ(CornerCode(view, 0, 0), 0);  // the outside makes three blocked cells
  EXPECT_TRUE(Tangent(4, 1, -1));
  EXPECT_FALSE(Tangent(4, 1, 1));
  EXPECT_FALSE(Tangent(4, -1, -1));
  EXPECT_TRUE(Tangent(4, 1, 0));
}

}  // namespace
}  // namespace floornav::planning::internal
