// Poses along a tour of waypoints, for tests and studies that render frames along a route
// without driving the simulated robot.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "floornav/core/geometry.h"

namespace floornav::sim {

struct TourWaypoint {
  Point2 p;
  bool spin = false;  // a full look around (2 pi in turn_rad steps) on arriving here
};

// Poses every step_m along each leg (heading along the leg), turning on the spot at each
// waypoint towards the next leg in steps of at most turn_rad. The first heading is 0.
inline std::vector<Pose2> MakeTour(const std::vector<TourWaypoint>& wps, double step_m,
                                   double turn_rad) {
  std::vector<Pose2> poses;
  double yaw = 0;
  for (std::size_t i = 0; i + 1 < wps.size(); ++i) {
    const Point2 a = wps[i].p, b = wps[i + 1].p;
    const double leg_yaw = std::atan2(b.y - a.y, b.x - a.x);
    if (wps[i].spin) {
      for (double t = 0; t < 2 * kPi; t += turn_rad) poses.push_back({a.x, a.y, yaw + t});
    }
    const double dyaw = AngleDifference(leg_yaw, yaw);
    const int turns = static_cast<int>(std::ceil(std::abs(dyaw) / turn_rad));
    for (int k = 1; k <= turns; ++k) poses.push_back({a.x, a.y, yaw + dyaw * k / turns});
    yaw = leg_yaw;
    const int n = std::max(1, static_cast<int>(std::ceil(Distance(a, b) / step_m)));
    for (int k = 1; k <= n; ++k) {
      const Point2 p = a + (b - a) * (static_cast<double>(k) / n);
      poses.push_back({p.x, p.y, yaw});
    }
  }
  return poses;
}

// A tour of the built-in office world: the corridor, then the four rooms through their doors,
// looking around in each.
inline std::vector<TourWaypoint> OfficeTourWaypoints() {
  return {{{1.5, 7.5}, true},   {{4.45, 7.5}},        {{4.45, 5.6}},        {{3.0, 3.5}, true},
          {{6.8, 2.0}, true},   {{7.3, 5.2}},         {{4.45, 5.6}},        {{4.45, 7.5}},
          {{14.45, 7.5}, true}, {{14.45, 5.6}},       {{13.5, 3.8}, true},  {{17.0, 2.5}, true},
          {{14.45, 5.6}},       {{14.45, 7.5}},       {{18.5, 7.5}, true},  {{15.45, 7.5}},
          {{15.45, 9.6}},       {{13.0, 12.5}, true}, {{17.5, 11.5}, true}, {{15.45, 9.6}},
          {{15.45, 7.5}},       {{6.45, 7.5}},        {{6.45, 9.6}},        {{2.2, 10.0}, true},
          {{2.0, 13.8}, true},  {{7.5, 13.5}, true},  {{6.45, 9.6}}};
}

}  // namespace floornav::sim
