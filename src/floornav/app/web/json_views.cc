// The web API's JSON views (json_views.h).
#include "floornav/app/web/json_views.h"

#include <algorithm>
#include <cmath>

#include "floornav/nav/explorer.h"

namespace floornav::app::web {
namespace {

constexpr std::size_t kMaxTrajectoryPoints = 600;

}  // namespace

using nlohmann::json;

double Round3(double v) { return std::isfinite(v) ? std::round(v * 1000.0) / 1000.0 : 0.0; }

json PointJson(Point2 p) { return json::array({Round3(p.x), Round3(p.y)}); }

json PoseJson(const Pose2& p) {
  return {{"x", Round3(p.x)}, {"y", Round3(p.y)}, {"yaw_rad", Round3(p.yaw_rad)}};
}

json PointsJson(const std::vector<Point2>& points, std::size_t max_points) {
  json out = json::array();
  if (points.empty()) return out;
  const std::size_t stride = (points.size() + max_points - 1) / max_points;
  for (std::size_t i = 0; i < points.size(); i += stride) out.push_back(PointJson(points[i]));
  if ((points.size() - 1) % stride != 0) out.push_back(PointJson(points.back()));
  return out;
}

json ExplorationJson(const nav::ExplorePicture* picture) {
  if (!picture) return nullptr;
  json frontiers = json::array();
  for (const nav::PictureFrontier& f : picture->frontiers) {
    json cells = json::array();
    for (Point2 c : f.cells) cells.push_back(PointJson(c));
    frontiers.push_back({{"centroid", PointJson(f.centroid)},
                         {"size_cells", f.size_cells},
                         {"fate", nav::ToString(f.fate)},
                         {"cells", std::move(cells)}});
  }
  json unreachable = json::array();
  for (Point2 p : picture->unreachable) unreachable.push_back(PointJson(p));
  json view = nullptr;
  if (picture->view) {
    json outline = json::array();
    for (Point2 p : picture->view_outline) outline.push_back(PointJson(p));
    view = {{"pose", PoseJson(picture->view->pose)},
            {"gain_m2", Round3(picture->view->gain_m2)},
            {"path_m", Round3(picture->view->path_m)},
            {"frontier", picture->view_frontier},
            {"outline", std::move(outline)}};
  }
  return {{"frontiers_total", picture->frontiers_total},
          {"frontiers", std::move(frontiers)},
          {"unreachable", std::move(unreachable)},
          {"view", std::move(view)}};
}

json SnapshotJson(const SessionSnapshot& s) {
  json sonar = json::array();
  for (const auto& r : s.sonar) {
    sonar.push_back({{"x", Round3(r.T_base_sonar.x)},
                     {"y", Round3(r.T_base_sonar.y)},
                     {"yaw_rad", Round3(r.T_base_sonar.yaw_rad)},
                     {"range_m", Round3(r.range_m)}});
  }
  return {
      {"sequence", s.sequence},
      {"time_s", Round3(s.time_s)},
      {"mode", s.mode},
      {"status", s.status_text},
      {"pose", PoseJson(s.T_map_base)},
      {"true_pose", s.true_pose ? PoseJson(*s.true_pose) : json(nullptr)},
      {"goal", s.goal ? PointJson(*s.goal) : json(nullptr)},
      {"path", PointsJson(s.path, 10000)},
      {"trajectory", PointsJson(s.trajectory, kMaxTrajectoryPoints)},
      {"linear_mps", Round3(s.linear_mps)},
      {"angular_radps", Round3(s.angular_radps)},
      {"localization_confidence", Round3(s.localization_confidence)},
      {"localized", s.localized},
      {"reference_map", s.has_reference_map},
      {"cycle_hz", Round3(s.cycle_hz)},
      {"camera_hz", Round3(s.camera_hz)},
      {"sonar",
       {{"beam_width_rad", Round3(s.sonar_beam_width_rad)},
        {"max_range_m", Round3(s.sonar_max_range_m)},
        {"readings", sonar}}},
      {"robot_radius_m", Round3(s.robot_radius_m)},
      {"exploration", ExplorationJson(s.exploration.get())},
      {"map_version", s.map_version},
      {"image_version", s.image_version},
  };
}

std::string Base64(const std::vector<std::uint8_t>& bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < bytes.size()) {
    const bool two = i + 1 < bytes.size();
    const unsigned v = (bytes[i] << 16) | (two ? bytes[i + 1] << 8 : 0);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += two ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

json MapJson(const MapLayer& layer, std::string_view name) {
  const auto& g = layer.grid.geometry();
  std::vector<std::uint8_t> cells(layer.grid.cells().size());
  std::transform(layer.grid.cells().begin(), layer.grid.cells().end(), cells.begin(),
                 [](mapping::CellState c) { return static_cast<std::uint8_t>(c); });
  return {
      {"layer", name},
      {"version", layer.version},
      {"width", g.width},
      {"height", g.height},
      {"resolution_m", g.resolution_m},
      {"origin", json::array({g.origin.x, g.origin.y})},
      {"encoding", "base64 uint8 row-major, row 0 at the bottom: 0 unknown, 1 free, 2 occupied"},
      {"cells", Base64(cells)}};
}

std::size_t JsonNestingDepth(std::string_view text) {
  std::size_t depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

}  // namespace floornav::app::web
