#include "floornav/eval/acceptance_report.h"

#include <fmt/format.h>

#include "floornav/eval/internal/report_json.h"

namespace floornav::eval {

using internal::FiniteOrNull;
using internal::PointJson;
using nlohmann::json;

json ToJson(const AcceptanceReport& r) {
  json j;
  j["keep_map"] = r.keep_map;
  j["continuous"] = r.continuous;
  j["total_goals"] = r.total_goals;
  j["total_false_reached"] = r.total_false_reached;
  j["total_reached"] = r.total_reached;
  j["total_collisions"] = r.total_collisions;
  j["reached_fraction"] = r.reached_fraction;
  j["mean_time_s"] = r.mean_time_s;
  j["mean_path_ratio"] = r.mean_path_ratio;
  j["wall_time_s"] = r.wall_time_s;
  j["worlds"] = json::array();
  for (const auto& w : r.worlds)
    j["worlds"].push_back({{"world", w.world},
                           {"people", w.people},
                           {"goals", w.goals},
                           {"reached", w.reached},
                           {"collisions", w.collisions},
                           {"false_reached", w.false_reached},
                           {"lost", w.lost},
                           {"relocalized", w.relocalized},
                           {"camera", w.camera},
                           {"mean_time_s", w.mean_time_s},
                           {"mean_path_ratio", w.mean_path_ratio}});
  j["goals"] = json::array();
  for (const auto& g : r.goals)
    j["goals"].push_back({{"world", g.world},
                          {"start", PointJson(g.start)},
                          {"goal", PointJson(g.goal)},
                          {"reached", g.reached},
                          {"collisions", g.collisions},
                          {"time_s", g.time_s},
                          {"distance_m", g.distance_m},
                          {"shortest_path_m", g.shortest_path_m},
                          {"path_ratio", FiniteOrNull(g.path_ratio)},
                          {"goal_error_m", g.goal_error_m},
                          {"final_position_error_m", g.final_position_error_m},
                          {"final_yaw_error_rad", g.final_yaw_error_rad},
                          {"carried_m", g.carried_m},
                          {"false_reached", g.false_reached},
                          {"relocalization_tried", g.relocalization_tried},
                          {"relocalized", g.relocalized},
                          {"relocalization_error_m", FiniteOrNull(g.relocalization_error_m)},
                          {"status", g.status}});
  return j;
}

std::string Summary(const AcceptanceReport& r) {
  std::string s = fmt::format(
      "acceptance: random reachable goals, {}\n",
      r.continuous ? "continuous (one robot, map and pose estimate per world, calibrated "
                     "camera, no resets, no carrying)"
      : r.keep_map ? "one run per world (map and pose estimate kept from goal to goal)"
                   : "each from where the last ended with the true pose and an empty map");
  for (const auto& w : r.worlds)
    s += fmt::format(
        "  {:<28} {:2d}/{:2d} reached  collisions {}  mean time {:5.1f} s  mean "
        "path ratio {:.2f}  people {}\n",
        w.world, w.reached, w.goals, w.collisions, w.mean_time_s, w.mean_path_ratio, w.people);
  for (const auto& w : r.worlds) {
    if (w.false_reached > 0)
      s += fmt::format("  {}: {} goals called reached with the robot truly 0.5 m or more away\n",
                       w.world, w.false_reached);
    if (w.lost > 0)
      s += fmt::format("  {}: relocalized against the built map {} times, found a pose {} times\n",
                       w.world, w.lost, w.relocalized);
  }
  // The goals that failed, with the navigator's last word: where to look first.
  int listed = 0;
  for (std::size_t i = 0; i < r.goals.size(); ++i) {
    const GoalOutcome& g = r.goals[i];
    if (g.reached && g.collisions == 0) continue;
    if (++listed > 12) {
      s += "  ... (acceptance.json lists every goal)\n";
      break;
    }
    s += fmt::format(
        "  {} ({:.1f}, {:.1f}) -> ({:.1f}, {:.1f}): {}{}{}\n", g.world, g.start.x, g.start.y,
        g.goal.x, g.goal.y, g.reached ? "reached" : g.status,
        g.collisions > 0 ? fmt::format(", {} collisions", g.collisions) : "",
        g.carried_m > 0 ? fmt::format(" (carried {:.2f} m to start)", g.carried_m) : "");
  }
  s += fmt::format(
      "  total {}/{} reached ({:.0f}%), {} collisions, {} falsely called reached, mean time "
      "{:.1f} s, mean path ratio {:.2f}, {:.0f} s wall\n",
      r.total_reached, r.total_goals, 100.0 * r.reached_fraction, r.total_collisions,
      r.total_false_reached, r.mean_time_s, r.mean_path_ratio, r.wall_time_s);
  return s;
}

}  // namespace floornav::eval
