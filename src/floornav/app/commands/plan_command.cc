// floornav plan --map FILE --from x,y --to x,y [--robot-width M] [--unknown free|obstacle]
//               [--exact] [--png OUT.png] [--json]
// floornav plan --map FILE.map --scen FILE.scen [--exact] [--json]
// Coordinates are metres in the map frame for YAML maps, and cell corners in the Moving AI
// convention (x right, y down, (x, y) = top-left corner of cell (x, y)) for .map files.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/core/image_io.h"
#include "floornav/core/json_text.h"
#include "floornav/planning/map_loading.h"
#include "floornav/planning/moving_ai.h"
#include "floornav/planning/planner.h"
#include "floornav/planning/planning_image.h"

namespace floornav::app {
namespace {

struct PlanArgs {
  std::string map;
  std::string from;
  std::string to;
  std::string scen;
  std::string png;
  std::optional<double> robot_width_m;
  std::string unknown;
  bool exact = false;
};

Expected<Point2> ParsePoint(const std::string& text, const char* flag) {
  double x = 0, y = 0;
  char comma = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%lf %c %lf %c", &x, &comma, &y, &extra) != 3 || comma != ',') {
    return MakeError(ErrorCode::kUsage, "{} expects x,y (two numbers), got '{}'", flag, text);
  }
  if (!std::isfinite(x) || !std::isfinite(y)) {
    return MakeError(ErrorCode::kUsage, "{} must be finite numbers, got '{}'", flag, text);
  }
  return Point2{x, y};
}

double Ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since)
      .count();
}

nlohmann::json PointJson(Point2 p) { return nlohmann::json::array({p.x, p.y}); }

Expected<void> RunScenarios(const PlanArgs& args, const planning::LoadedMap& map,
                            planning::VisibilityPlanner& planner, double build_ms, bool json) {
  auto queries = planning::LoadMovingAiScenarios(args.scen);
  if (!queries) return tl::unexpected(queries.error());
  const int h = map.grid.height();
  const bool moving_ai = map.format == planning::MapFormat::kMovingAi;
  int ok = 0, failed = 0, matched = 0;
  double total_ms = 0.0, max_rel = 0.0;
  for (std::size_t i = 0; i < queries->size(); ++i) {
    const auto& q = (*queries)[i];
    if (moving_ai && (q.map_width != map.grid.width() || q.map_height != h)) {
      return MakeError(ErrorCode::kInvalidArgument,
                       "{}: query {} is for a {} x {} map but {} is {} x {}", args.scen, i,
                       q.map_width, q.map_height, args.map, map.grid.width(), h);
    }
    const Point2 s = moving_ai ? planning::MovingAiCornerToMap(q.start_x, q.start_y, h)
                               : Point2{double(q.start_x), double(q.start_y)};
    const Point2 g = moving_ai ? planning::MovingAiCornerToMap(q.goal_x, q.goal_y, h)
                               : Point2{double(q.goal_x), double(q.goal_y)};
    const auto t0 = std::chrono::steady_clock::now();
    auto r = planner.Plan(s, g);
    const double ms = Ms(t0);
    total_ms += ms;
    nlohmann::json j;
    j["index"] = i;
    j["bucket"] = q.bucket;
    j["start"] = {q.start_x, q.start_y};
    j["goal"] = {q.goal_x, q.goal_y};
    j["reference_length"] = q.reference_length;
    j["time_ms"] = ms;
    if (r) {
      ++ok;
      j["status"] = "ok";
      j["length"] = r->path.length_m;
      if (q.reference_length > 0) {
        const double rel = std::abs(r->path.length_m - q.reference_length) / q.reference_length;
        max_rel = std::max(max_rel, rel);
        if (rel <= 1e-4) ++matched;
      }
    } else {
      ++failed;
      j["status"] = std::string(ToString(r.error().code));
      j["length"] = -1;
      j["message"] = r.error().message;
      if (q.reference_length < 0 && r.error().code == ErrorCode::kNoPath) ++matched;
    }
    if (json) {
      std::printf("%s\n", JsonText(j).c_str());
    } else {
      std::printf("%5zu  (%d,%d) -> (%d,%d)  length %.6f  reference %.6f  %.3f ms%s\n", i,
                  q.start_x, q.start_y, q.goal_x, q.goal_y, r ? r->path.length_m : -1.0,
                  q.reference_length, ms, r ? "" : ("  " + r.error().message).c_str());
    }
  }
  const std::string summary = fmt::format(
      "{} queries: {} planned, {} failed; {} match the reference within 1e-4 (max relative "
      "difference {:.2e}); build {:.1f} ms, mean query {:.3f} ms",
      queries->size(), ok, failed, matched, max_rel, build_ms,
      queries->empty() ? 0.0 : total_ms / queries->size());
  std::fprintf(json ? stderr : stdout, "%s\n", summary.c_str());
  return {};
}

Expected<void> Run(const PlanArgs& args, const GlobalOptions& globals) {
  auto config = LoadFloornavConfig(globals);
  if (!config) return tl::unexpected(config.error());
  planning::PlannerOptions options = config->planning;
  if (args.robot_width_m) options.robot_width_m = *args.robot_width_m;
  if (!args.unknown.empty()) options.unknown = args.unknown;
  if (args.exact) options.exact = true;
  if (auto ok = planning::Validate(options); !ok) {
    return MakeError(ErrorCode::kUsage, "{}", ok.error().message);
  }
  if (args.scen.empty() && (args.from.empty() || args.to.empty())) {
    return MakeError(ErrorCode::kUsage, "give --from x,y and --to x,y, or --scen FILE.scen");
  }
  // Usage errors before any file is read.
  Point2 from, to;
  if (args.scen.empty()) {
    auto f = ParsePoint(args.from, "--from");
    if (!f) return tl::unexpected(f.error());
    auto t = ParsePoint(args.to, "--to");
    if (!t) return tl::unexpected(t.error());
    from = *f;
    to = *t;
  }
  auto map = planning::LoadPlanningMap(args.map);
  if (!map) return tl::unexpected(map.error());
  planning::VisibilityPlanner planner(options);
  const auto t_build = std::chrono::steady_clock::now();
  if (auto ok = planner.SetMap(map->grid); !ok) {
    return MakeError(ok.error().code, "{}: {}", args.map, ok.error().message);
  }
  const double build_ms = Ms(t_build);
  if (!args.scen.empty()) return RunScenarios(args, *map, planner, build_ms, globals.json);

  const bool moving_ai = map->format == planning::MapFormat::kMovingAi;
  const int h = map->grid.height();
  const Point2 s = moving_ai ? planning::MovingAiCornerToMap(from.x, from.y, h) : from;
  const Point2 g = moving_ai ? planning::MovingAiCornerToMap(to.x, to.y, h) : to;
  auto user = [&](Point2 p) { return moving_ai ? planning::MapToMovingAiCorner(p, h) : p; };
  const auto t_plan = std::chrono::steady_clock::now();
  auto result = planner.Plan(s, g);
  const double plan_ms = Ms(t_plan);
  if (!args.png.empty()) {
    const cv::Mat image =
        planning::DrawPlanningImage(planner, map->grid, result ? &*result : nullptr);
    if (auto ok = WriteImageAtomic(args.png, image); !ok) return ok;
  }
  if (!result) return tl::unexpected(result.error());
  const auto stats = planner.Stats();
  const char* unit = moving_ai ? "cells" : "m";
  if (globals.json) {
    nlohmann::json j;
    j["status"] = "ok";
    j["length"] = result->path.length_m;
    j["unit"] = unit;
    nlohmann::json wps = nlohmann::json::array();
    for (const Point2& p : result->path.waypoints) wps.push_back(PointJson(user(p)));
    j["waypoints"] = wps;
    j["start_escaped"] = result->start_escaped;
    j["start_used"] = PointJson(user(result->start_used));
    j["goal_moved"] = result->goal_moved;
    j["goal_used"] = PointJson(user(result->goal_used));
    j["graph_nodes"] = stats.graph_nodes;
    j["graph_links"] = stats.graph_links;
    j["expanded_nodes"] = result->stats.expanded_nodes;
    j["build_ms"] = build_ms;
    j["plan_ms"] = plan_ms;
    std::printf("%s\n", JsonText(j).c_str());
    return {};
  }
  std::printf("status: ok\nlength: %.6f %s\nwaypoints:", result->path.length_m, unit);
  for (const Point2& p : result->path.waypoints) {
    const Point2 u = user(p);
    std::printf(" (%.4f, %.4f)", u.x, u.y);
  }
  std::printf("\n");
  if (result->start_escaped) {
    const Point2 u = user(result->start_used);
    std::printf("start escaped the grown zone to (%.4f, %.4f)\n", u.x, u.y);
  }
  if (result->goal_moved) {
    const Point2 u = user(result->goal_used);
    std::printf("goal moved to the nearest reachable point (%.4f, %.4f)\n", u.x, u.y);
  }
  std::printf("graph: %lld corners, %lld links computed, %lld expanded\n",
              static_cast<long long>(stats.graph_nodes), static_cast<long long>(stats.graph_links),
              static_cast<long long>(result->stats.expanded_nodes));
  std::printf("time: build %.2f ms, plan %.3f ms\n", build_ms, plan_ms);
  return {};
}

FLOORNAV_COMMAND(plan, "plan", "Plan the shortest safe path on a map (visibility graph, A*)") {
  auto args = std::make_shared<PlanArgs>();
  cmd.add_option("--map", args->map, "map: ROS map_server .yaml or Moving AI .map")->required();
  cmd.add_option("--from", args->from, "start x,y (metres; cell corners for .map)");
  cmd.add_option("--to", args->to, "goal x,y (metres; cell corners for .map)");
  cmd.add_option("--scen", args->scen, "Moving AI .scen file: plan every query");
  cmd.add_option("--robot-width", args->robot_width_m,
                 "robot width in metres (default: the robot model's planning width, 0.5)")
      ->check(CLI::NonNegativeNumber);
  cmd.add_option("--unknown", args->unknown, "unknown cells: free (default) or obstacle")
      ->check(CLI::IsMember({"free", "obstacle"}));
  cmd.add_flag("--exact", args->exact, "no growth or smoothing: exact cell obstacles");
  cmd.add_option("--png", args->png, "draw the C-space, graph and path to this PNG");
  return [args](const GlobalOptions& globals) { return Run(*args, globals); };
}

}  // namespace
}  // namespace floornav::app
