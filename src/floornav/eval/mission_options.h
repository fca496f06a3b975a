// The options of `floornav mission` (the `mission:` section of the configuration; the
// command's flags override them).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"

namespace floornav::eval {

struct MissionOptions {
  std::string world = "office";          // "office", a world YAML or a ROS map YAML
  std::optional<Point2> goal;            // phase 2 goal (default: the world's first goal)
  std::optional<Point2> second_goal;     // phase 3 goal (default: the world's second goal)
  std::optional<std::string> goal_name;  // instead of goal: one of the world's named goals
  std::optional<std::string> second_goal_name;
  bool explore = false;                    // phase 2 explores instead of going to a goal
  std::string robot = "sim";               // "sim", "p2os-sim" or (a real robot) "p2os:DEVICE"
  std::optional<std::string> camera_file;  // skip calibration, use this camera file
  // Non-empty: record the run here (camera frames with odometry, sonar, command, true pose;
  // docs/recording-format.md), for `floornav replay` and `floornav map --recording`.
  std::string record_dir;
  // Non-empty: a ROS map YAML in the world's frame (an explored map: a previous mission's
  // out/map.yaml). The navigator has it as its reference from the start (it plans with it and
  // corrects its pose against it), and after the kidnapping it relocalizes against it instead of
  // the map it built; with kidnap_spot "known" the kidnapping spot is one this map knows.
  std::string reference_map;
  bool kidnap = true;  // run phase 3
  // Where phase 3 carries the robot: "random" (the default), any clear reachable place drawn
  // without looking at the map it relocalizes in (a robot's day: a place it cannot recognise
  // is a failed or wrong relocalization, reported as such), or "known", a place that map knows
  // well (the best known of random clear places; the paper's experiment and `make demo`).
  std::string kidnap_spot = "random";
  // Before the kidnapping, the robot may turn this much in place at the first goal; 0 = none
  // (the default: the pose tracker drifts in heading while the robot turns on the spot and
  // warps the map it is carried into).
  double look_around_rad = 0.0;
  // Then it surveys the room within this many simulated seconds (0 = none): it drives towards
  // the unmapped edges of the floor it has seen within 5 m of the goal (where the walls beyond
  // the mapping range are), one after the other, so that the room it will be carried within
  // is mapped. Reported as the phase "survey".
  double survey_s = 90.0;
  double control_period_s = 0.1;   // one navigator cycle and simulator step
  int frame_every = 2;             // a camera frame every this many cycles
  double phase_timeout_s = 300.0;  // simulated seconds per driving phase
  // Every this many simulated seconds of driving, the run so far is handed to the caller to keep
  // (`floornav mission` writes map, trajectory and report, the report marked "complete":
  // false), so a killed process loses at most this much; 0 = never. It only reads the run's
  // state: the run is the same with or without it.
  double autosave_period_s = 5.0;
  std::uint64_t seed = 1;  // random goals and the kidnapping pose
  // A simulated calibration worse than this against the true camera is reported; with
  // exact_camera_fallback it is replaced by the exact camera, as is a failed calibration.
  // Without it (the default, as a real robot) a failed calibration ends the mission with its
  // error and one outside the limits is used as it is.
  double max_calibration_error_m = 0.05;
  double max_calibration_alpha_error_deg = 2.0;
  bool exact_camera_fallback = false;
};

template <class V>
void VisitFields(MissionOptions& o, V& v) {
  v("world", o.world);
  v("goal", o.goal);
  v("second_goal", o.second_goal);
  v("goal_name", o.goal_name);
  v("second_goal_name", o.second_goal_name);
  v("explore", o.explore);
  v("robot", o.robot);
  v("camera_file", o.camera_file);
  v("record_dir", o.record_dir);
  v("reference_map", o.reference_map);
  v("kidnap", o.kidnap);
  v("kidnap_spot", o.kidnap_spot);
  v("look_around_rad", o.look_around_rad);
  v("survey_s", o.survey_s);
  v("control_period_s", o.control_period_s);
  v("frame_every", o.frame_every);
  v("phase_timeout_s", o.phase_timeout_s);
  v("autosave_period_s", o.autosave_period_s);
  v("seed", o.seed);
  v("max_calibration_error_m", o.max_calibration_error_m);
  v("max_calibration_alpha_error_deg", o.max_calibration_alpha_error_deg);
  v("exact_camera_fallback", o.exact_camera_fallback);
}

// kConfig naming the field: periods and timeouts positive, frame_every >= 1, the look-around,
// the survey and the autosave period not negative, the calibration limits positive, kidnap_spot
// known or random.
Expected<void> Validate(const MissionOptions& o);

}  // namespace floornav::eval
