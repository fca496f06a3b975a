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

TEST(LatticeTest, SectorScanFindsTheVisibleCornersInsideTheSector) {
  std::mt19937 rng(10);
  std::uniform_int_distribution<int> small(0, 4);
  std::bernoulli_distribution coin(0.5);
  for (int trial = 0; trial < 40; ++trial) {
    const RandomGrid g = MakeGrid(rng, 13, 12, trial % 2 ? 0.2 : 0.35);
    const auto codes = Codes(g);
    LatticeIndex index;
    index.Build(g.view());
    for (int k = 0; k < 60; ++k) {
      const int ox = std::uniform_int_distribution<int>(0, g.w)(rng);
      const int oy = std::uniform_int_distribution<int>(0, g.h)(rng);
      const int qx = coin(rng) ? 1 : -1, qy = coin(rng) ? 1 : -1;
      SlopeBound lo{small(rng), small(rng), coin(rng)}, hi{small(rng), small(rng), coin(rng)};
      if (lo.num == 0 && lo.den == 0) lo.den = 1;
      if (hi.num == 0 && hi.den == 0) hi.den = 1;
      // lo <= hi (infinity = den 0).
      auto value = [](SlopeBound b) { return b.den == 0 ? 1e9 : double(b.num) / b.den; };
      if (value(hi) < value(lo)) std::swap(lo, hi);
      std::set<std::pair<int, int>> found;
      ScanSector(
          g.view(), index, codes, ox, oy, qx, qy, lo, hi,
          [&](int x, int y) {
            EXPECT_TRUE(found.insert({x, y}).second) << "reported twice";
          },
          nullptr);
      for (int y = 0; y <= g.h; ++y) {
        for (int x = 0; x <= g.w; ++x) {
          if (!codes[y * (g.w + 1) + x] || (x == ox && y == oy)) continue;
          const long dx = (x - ox) * qx, dy = (y - oy) * qy;
          if (dx < 0 || dy < 0) continue;
          // Local slope dx / dy against the bounds, exactly.
          auto cmp = [](long n1, long d1, long n2, long d2) {  // sign of n1/d1 - n2/d2
            const long a = n1 * d2, b = n2 * d1;
            return d1 == 0 && d2 == 0 ? 0 : (a > b) - (a < b);
          };
          const int c_lo = cmp(dx, dy, lo.den == 0 ? 1 : lo.num, lo.den);
          const int c_hi = cmp(dx, dy, hi.den == 0 ? 1 : hi.num, hi.den);
          const bool inside =
              (c_lo > 0 || (c_lo == 0 && !lo.open)) && (c_hi < 0 || (c_hi == 0 && !hi.open));
          const bool visible = inside && testing::ReferenceVisible(g.fn(), {double(ox), double(oy)},
                                                                   {double(x), double(y)});
          ASSERT_EQ(found.count({x, y}) == 1, visible)
              << "trial " << trial << " from (" << ox << "," << oy << ") to (" << x << "," << y
              << ") quadrant " << qx << "," << qy << " [" << lo.num << "/" << lo.den
              << (lo.open ? " open" : "") << ", " << hi.num << "/" << hi.den
              << (hi.open ? " open" : "") << "]";
        }
      }
    }
  }
}

// Every corner is in the index with its code, and updating changed rows equals a rebuild.
TEST(LatticeTest, IndexListsEveryCornerAndUpdatesLikeARebuild) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 30; ++trial) {
    RandomGrid g = MakeGrid(rng, 17, 13, trial % 2 ? 0.2 : 0.45);
    LatticeIndex index;
    index.Build(g.view());
    auto check = [&](const LatticeIndex& idx) {
      for (int y = 0; y <= g.h; ++y) {
        std::vector<std::uint8_t> row(static_cast<std::size_t>(g.w) + 1, 0);
        for (const auto& p : idx.Points(y)) row[static_cast<std::size_t>(p.x)] = p.code;
        for (int x = 0; x <= g.w; ++x) {
          ASSERT_EQ(row[static_cast<std::size_t>(x)], CornerCode(g.view(), x, y))
              << "trial " << trial << " at (" << x << "," << y << ")";
        }
      }
    };
    check(index);
    // Change two rows, update them, compare with a rebuild.
    const int y0 = trial % g.h, y1 = std::min(g.h - 1, y0 + 1);
    for (int y = y0; y <= y1; ++y) {
      for (int x = 0; x < g.w; ++x) g.cells[y * g.w + x] ^= (x + trial) % 3 == 0;
    }
    index.UpdateRows(g.view(), y0, y1);
    check(index);
    LatticeIndex fresh;
    fresh.Build(g.view());
    for (int y = 0; y < g.h; ++y) {
      ASSERT_EQ(index.Runs(y).size(), fresh.Runs(y).size()) << "row " << y;
      for (std::size_t i = 0; i < fresh.Runs(y).size(); ++i) {
        EXPECT_EQ(index.Runs(y)[i].s, fresh.Runs(y)[i].s);
        EXPECT_EQ(index.Runs(y)[i].e, fresh.Runs(y)[i].e);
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
