#include "floornav/sim/crowd.h"

#include <gtest/gtest.h>

#include <cmath>

#include "floornav/sim/renderer.h"
#include "floornav/sim/simulator.h"

namespace floornav::sim {
namespace {

// The office's free floor at 0.05 m: a person's disc at p touches no occupied cell.
bool DiscFree(const mapping::OccupancyGrid& g, Point2 p, double r) {
  const double res = g.resolution_m();
  for (double dy = -r; dy <= r; dy += res / 2) {
    for (double dx = -r; dx <= r; dx += res / 2) {
      if (dx * dx + dy * dy > r * r) continue;
      if (g.StateAt(p + Point2{dx, dy}) != mapping::CellState::kFree) return false;
    }
  }
  return true;
}

TEST(CrowdTest, PeopleWalkOnlyWhereAPersonFits) {
  World w = MakeOfficeWorld();
  const std::size_t own = w.people.size();
  CrowdOptions o;
  o.count = 8;
  o.seed = 1003;
  ASSERT_TRUE(AddCrowd(w, o)) << "office";
  ASSERT_EQ(w.people.size(), own + 8);
  const mapping::OccupancyGrid g = RasterizeWorld(w, 0.05);
  for (std::size_t i = own; i < w.people.size(); ++i) {
    const Person& p = w.people[i];
    EXPECT_GE(p.waypoints.size(), 2u);
    EXPECT_GE(p.speed_mps, o.min_speed_mps);
    EXPECT_LE(p.speed_mps, o.max_speed_mps);
    EXPECT_GE(Distance(PersonPositionAt(p, 0.0), w.start.translation()), o.start_clearance_m);
    // One full walk round the loop, every 5 cm.
    double length = 0;
    for (std::size_t k = 0; k < p.waypoints.size(); ++k)
      length += Distance(p.waypoints[k], p.waypoints[(k + 1) % p.waypoints.size()]);
    EXPECT_GT(length, 2 * o.min_leg_m);
    for (double s = 0; s < length; s += 0.05) {
      const Point2 at = PersonPositionAt(p, s / p.speed_mps);
      ASSERT_TRUE(DiscFree(g, at, p.radius_m)) << "person " << i << " at " << at.x << "," << at.y;
    }
  }
}

TEST(CrowdTest, TheSameSeedGivesTheSamePeopleAnotherSeedOthers) {
  CrowdOptions o;
  o.count = 4;
  o.seed = 1010;
  World a = MakeOfficeWorld(), b = MakeOfficeWorld(), c = MakeOfficeWorld();
  ASSERT_TRUE(AddCrowd(a, o));
  ASSERT_TRUE(AddCrowd(b, o));
  o.seed = 1011;
  ASSERT_TRUE(AddCrowd(c, o));
  ASSERT_EQ(a.people.size(), b.people.size());
  bool differs = false;
  for (std::size_t i = 0; i < a.people.size(); ++i) {
    ASSERT_EQ(a.people[i].waypoints.size(), b.people[i].waypoints.size());
    for (std::size_t k = 0; k < a.people[i].waypoints.size(); ++k)
      EXPECT_EQ(a.people[i].waypoints[k], b.people[i].waypoints[k]);
    EXPECT_EQ(a.people[i].speed_mps, b.people[i].speed_mps);
    EXPECT_EQ(a.people[i].start_offset_m, b.people[i].start_offset_m);
    differs |= a.people[i].waypoints != c.people[i].waypoints;
  }
  EXPECT_TRUE(differs);
}

TEST(CrowdTest, TheSonarSeesAPersonOfTheCrowd) {
  World w = MakeOfficeWorld();
  w.people.clear();
  CrowdOptions o;
  o.count = 1;
  o.seed = 1020;
  ASSERT_TRUE(AddCrowd(w, o));
  ASSERT_EQ(w.people.size(), 1u);
  // The robot stands 1 m from the person, facing it, clear of any wall.
  const Point2 at = PersonPositionAt(w.people[0], 0.0);
  SimulatorOptions so;
  so.sonar.noise_sigma_m = 0;
  const World bare = [&] {
    World b = w;
    b.people.clear();
    return b;
  }();
  for (double yaw = 0; yaw < 2 * M_PI; yaw += M_PI / 8) {
    const Pose2 robot{at.x - std::cos(yaw), at.y - std::sin(yaw), yaw};
    Simulator with(w, so), without(bare, so);
    if (with.FootprintCollides(robot)) continue;
    const auto seen = with.TrueSonarRanges(robot);
    const auto empty = without.TrueSonarRanges(robot);
    // The front sonars (P3-DX transducers 3 and 4 look 10 degrees off ahead, mounted ahead of
    // the axle) find the person's near side, less than 1 m - radius away, where the bare world
    // has nothing that near.
    const double front = std::min(seen[3], seen[4]);
    if (std::min(empty[3], empty[4]) < 1.0) continue;  // a wall nearer than the person
    EXPECT_LT(front, 1.0 - w.people[0].radius_m + 0.02);
    EXPECT_GT(front, 0.5);
    return;
  }
  FAIL() << "no clear pose 1 m from the person";
}

TEST(CrowdTest, AWorldYamlCrowdBecomesPeople) {
  auto w = ParseWorldYaml(R"(
walls:
  - points: [[0, 0], [12, 0], [12, 8], [0, 8], [0, 0]]
start: [2, 2, 0]
crowd: {count: 3, seed: 1030}
)",
                          "hall.yaml");
  ASSERT_TRUE(w) << w.error().ToString();
  EXPECT_EQ(w->people.size(), 3u);
  EXPECT_FALSE(w->crowd.has_value());
  auto bad = ParseWorldYaml("crowd: {count: 2, min_speed_mps: 2, max_speed_mps: 1}\n", "bad.yaml");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kConfig);
}

TEST(CrowdTest, NoFloorForAPersonIsSaid) {
  auto w = ParseWorldYaml(R"(
bounds_min: [0, 0]
bounds_max: [0.5, 0.5]
walls:
  - points: [[0, 0], [0.5, 0], [0.5, 0.5], [0, 0.5], [0, 0]]
start: [0.25, 0.25, 0]
)",
                          "box.yaml");
  ASSERT_TRUE(w);
  CrowdOptions o;
  o.count = 1;
  auto ok = AddCrowd(*w, o);
  ASSERT_FALSE(ok);
  EXPECT_EQ(ok.error().code, ErrorCode::kNoPath);
}

}  // namespace
}  // namespace floornav::sim
