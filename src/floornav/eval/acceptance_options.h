// The options of `floornav acceptance` (the `acceptance:` section of the configuration; the
// command's flags override them).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "floornav/core/error.h"

namespace floornav::eval {

struct AcceptanceOptions {
  // World names or files ("office", a world YAML, a ROS map YAML). Empty: the command's default
  // set, the office and three real building maps from the shared data folder.
  std::vector<std::string> worlds;
  int goals_per_world = 20;
  double min_goal_distance_m = 2.0;
  double max_goal_distance_m = 12.0;
  double goal_timeout_s = 200.0;  // simulated seconds per goal
  double control_period_s = 0.1;
  int frame_every = 2;
  std::uint64_t seed = 1;
  std::string robot = "sim";  // "sim" or "p2os-sim"
  // false: every goal is its own trial from where the previous one ended (true pose known,
  // empty map); true: one run per world, the map and the pose estimate carry over from goal
  // to goal (odometry drift and map errors accumulate, one bad map fails the goals after it).
  bool keep_map = false;
  // One robot, one map and one pose estimate for the whole run per world (keep_map implied):
  // the camera from the simulated calibration in that world, the pose given once at the
  // world's start, no true-pose starts, no carrying. A goal the navigator gives up on (or runs
  // out of time for) is reported failed; the navigator then relocalizes against the map it
  // built (its reference from then on) before the next goal.
  bool continuous = false;
  // Continuous mode: after every goal reached (not only after a failure) the map built so far
  // becomes the navigator's reference, so its tracking match corrects the drift against the
  // places it mapped before.
  bool reference_every_goal = false;
  // People added on random loops through the free floor (sim::AddCrowd, 0.5-1.2 m/s, drawn from
  // the seed): -1 = kDefaultMapPeople in a ROS map world (which has none of its own) and none
  // elsewhere; otherwise this many in every world.
  int people = -1;
};

// The people a ROS map world gets when AcceptanceOptions::people is -1.
inline constexpr int kDefaultMapPeople = 5;

template <class V>
void VisitFields(AcceptanceOptions& o, V& v) {
  v("worlds", o.worlds);
  v("goals_per_world", o.goals_per_world);
  v("min_goal_distance_m", o.min_goal_distance_m);
  v("max_goal_distance_m", o.max_goal_distance_m);
  v("goal_timeout_s", o.goal_timeout_s);
  v("control_period_s", o.control_period_s);
  v("frame_every", o.frame_every);
  v("seed", o.seed);
  v("robot", o.robot);
  v("keep_map", o.keep_map);
  v("continuous", o.continuous);
  v("reference_every_goal", o.reference_every_goal);
  v("people", o.people);
}

// kConfig naming the field: at least one goal, 0 <= min <= max goal distance, the timeout and
// the period positive, frame_every >= 1, people >= -1.
Expected<void> Validate(const AcceptanceOptions& o);

}  // namespace floornav::eval
