// Test-only: the worlds of sim_bench, shared with the test that checks its peers.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "floornav/core/geometry.h"
#include "floornav/sim/world.h"

namespace floornav::sim::testing {

// A flat world of n short walls scattered on a 40 m x 40 m floor, and the robot in its centre
// looking at them.
inline World FlatWalls(int n) {
  World w;
  w.name = "walls";
  w.bounds_min = {-20, -20};
  w.bounds_max = {20, 20};
  std::uint32_t s = 12345;
  auto rnd = [&] {
    s = s * 1664525u + 1013904223u;
    return (s >> 8) / 16777216.0;
  };
  for (int i = 0; i < n; ++i) {
    Point2 a{-19 + 38 * rnd(), -19 + 38 * rnd()};
    if (Norm(a) < 2.0) a = a * (2.0 / std::max(0.1, Norm(a)));
    const double ang = 2 * kPi * rnd();
    Wall wall;
    wall.points = {a, a + Point2{std::cos(ang), std::sin(ang)} * 0.8};
    wall.height_m = 1.0;
    w.walls.push_back(wall);
  }
  w.start = {0, 0, 0};
  return w;
}

}  // namespace floornav::sim::testing
