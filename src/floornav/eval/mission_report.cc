#include "floornav/eval/mission_report.h"

#include <fmt/format.h>

#include "floornav/eval/internal/report_json.h"

namespace floornav::eval {

using internal::OptionalJson;
using internal::PointJson;
using nlohmann::json;

json ToJson(const PhaseReport& p) {
  json j;
  j["name"] = p.name;
  j["reached"] = p.reached;
  j["mode"] = p.mode;
  j["status"] = p.status;
  j["collisions"] = p.collisions;
  j["time_s"] = p.time_s;
  j["distance_m"] = p.distance_m;
  j["start"] = PointJson(p.start);
  j["goal"] = p.goal ? PointJson(*p.goal) : json(nullptr);
  j["goal_error_m"] = p.goal_error_m;
  j["shortest_path_m"] = OptionalJson(p.shortest_path_m);
  j["path_ratio"] = OptionalJson(p.path_ratio);
  j["final_position_error_m"] = p.final_position_error_m;
  j["final_yaw_error_rad"] = p.final_yaw_error_rad;
  j["localization_time_s"] = OptionalJson(p.localization_time_s);
  j["localization_error_m"] = OptionalJson(p.localization_error_m);
  j["localization_yaw_error_rad"] = OptionalJson(p.localization_yaw_error_rad);
  j["replans"] = p.replans;
  j["sonar_stops"] = p.sonar_stops;
  j["give_ways"] = p.give_ways;
  j["sonar_obstacles"] = p.sonar_obstacles;
  j["stalls"] = p.stalls;
  j["recoveries"] = p.recoveries;
  j["relocalizations"] = p.relocalizations;
  j["map_accuracy"] = {{"agreement", p.map.agreement},
                       {"free_precision", p.map.free_precision},
                       {"free_coverage", p.map.free_coverage},
                       {"known_cells", p.map.known_cells}};
  return j;
}

json ToJson(const ExplorationReport& e) {
  json j;
  j["strategy"] = e.strategy;
  j["reachable_m2"] = e.reachable_m2;
  j["mapped_m2"] = e.mapped_m2;
  j["coverage"] = e.coverage;
  j["obstacle_precision"] = e.obstacle_precision;
  j["obstacle_precision_within_0_3m"] = e.obstacle_precision_03;
  j["obstacle_cells"] = e.obstacle_cells;
  j["time_s"] = e.time_s;
  j["distance_m"] = e.distance_m;
  j["distance_per_m2"] = OptionalJson(e.distance_per_m2);
  j["time_to_90_s"] = OptionalJson(e.time_to_90_s);
  j["time_to_95_s"] = OptionalJson(e.time_to_95_s);
  j["timed_out"] = e.timed_out;
  j["series"] = json::array();
  for (const CoverageSample& c : e.series)
    j["series"].push_back({{"time_s", c.time_s},
                           {"distance_m", c.distance_m},
                           {"coverage", c.coverage},
                           {"mapped_m2", c.mapped_m2}});
  return j;
}

json ToJson(const MissionReport& r) {
  json j;
  j["complete"] = r.complete;
  j["interrupted_by"] = r.interrupted_by.empty() ? json(nullptr) : json(r.interrupted_by);
  j["world"] = r.world;
  j["robot"] = r.robot;
  j["camera_source"] = r.camera_source;
  j["calibration"] = r.calibration;
  j["phases"] = json::array();
  for (const auto& p : r.phases) j["phases"].push_back(ToJson(p));
  j["sim_time_s"] = r.sim_time_s;
  j["wall_time_s"] = r.wall_time_s;
  j["median_cycle_ms"] = r.median_cycle_ms;
  j["total_collisions"] = r.total_collisions;
  j["kidnap_pose"] = r.kidnap_pose
                         ? json::array({r.kidnap_pose->x, r.kidnap_pose->y, r.kidnap_pose->yaw_rad})
                         : json(nullptr);
  j["notes"] = r.notes;
  if (r.exploration) j["exploration"] = ToJson(*r.exploration);
  return j;
}

std::string Summary(const MissionReport& r) {
  std::string s =
      fmt::format("mission on {} ({} robot), camera: {}\n", r.world, r.robot, r.camera_source);
  if (!r.interrupted_by.empty())
    s += fmt::format("  stopped by {} after {:.0f} s simulated\n", r.interrupted_by, r.sim_time_s);
  for (const auto& p : r.phases) {
    const bool survey = p.name == "survey";  // no goal: it ends on time
    s += fmt::format("  {:<10} {:<8} {:5.1f} s  {:5.1f} m", p.name,
                     survey ? "done" : (p.reached ? "reached" : "NOT reached"), p.time_s,
                     p.distance_m);
    if (p.path_ratio) s += fmt::format("  path x{:.2f} of shortest", *p.path_ratio);
    s += fmt::format("  collisions {}", p.collisions);
    if (p.localization_error_m)
      s += fmt::format("  localized in {:.0f} s, error {:.2f} m", *p.localization_time_s,
                       *p.localization_error_m);
    s += fmt::format("  pose error {:.2f} m  map agreement {:.0f}%\n", p.final_position_error_m,
                     100.0 * p.map.agreement);
    if (!p.reached && !survey) s += "             " + p.status + "\n";
  }
  if (const auto& e = r.exploration)
    s += fmt::format(
        "  explored ({}): {:.1f}% of {:.0f} m2 reachable floor mapped in {:.0f} s, {:.1f} m "
        "driven ({:.2f} m per m2), obstacle precision {:.3f} ({:.3f} within 0.3 m){}\n",
        e->strategy, 100.0 * e->coverage, e->reachable_m2, e->time_s, e->distance_m,
        e->distance_per_m2.value_or(0.0), e->obstacle_precision, e->obstacle_precision_03,
        e->timed_out ? " (stopped at the time limit)" : "");
  s += fmt::format("  {:.0f} s simulated in {:.1f} s; median navigator cycle {:.2f} ms\n",
                   r.sim_time_s, r.wall_time_s, r.median_cycle_ms);
  for (const auto& n : r.notes) s += "  note: " + n + "\n";
  return s;
}

}  // namespace floornav::eval
