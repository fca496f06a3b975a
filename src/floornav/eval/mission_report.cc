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

json ToJson(const MissionReport& r) {
  json j;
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
  return j;
}

std::string Summary(const MissionReport& r) {
  std::string s =
      fmt::format("mission on {} ({} robot), camera: {}\n", r.world, r.robot, r.camera_source);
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
  s += fmt::format("  {:.0f} s simulated in {:.1f} s; median navigator cycle {:.2f} ms\n",
                   r.sim_time_s, r.wall_time_s, r.median_cycle_ms);
  for (const auto& n : r.notes) s += "  note: " + n + "\n";
  return s;
}

}  // namespace floornav::eval
