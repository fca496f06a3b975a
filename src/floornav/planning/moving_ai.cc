#include "floornav/planning/moving_ai.h"

#include <charconv>
#include <cmath>
#include <sstream>

#include "floornav/core/checked.h"
#include "floornav/core/file_util.h"
#include "floornav/core/limits.h"

namespace floornav::planning {

namespace {

std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::string line;
  std::istringstream in(text);
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

}  // namespace

Expected<mapping::OccupancyGrid> ParseMovingAiMap(const std::string& text,
                                                  const std::string& source) {
  const std::vector<std::string> lines = SplitLines(text);
  int width = -1, height = -1;
  std::size_t i = 0;
  bool saw_map = false;
  for (; i < lines.size(); ++i) {
    std::istringstream words(lines[i]);
    std::string key;
    words >> key;
    if (key.empty()) continue;
    if (key == "map") {
      saw_map = true;
      ++i;
      break;
    }
    if (key == "type") continue;
    if (key == "height" || key == "width") {
      long value = -1;
      if (!(words >> value) || value <= 0 || value > 100000) {
        return MakeError(ErrorCode::kParse, "{}:{}: expected a positive {}, got '{}'", source,
                         i + 1, key, lines[i]);
      }
      (key == "height" ? height : width) = static_cast<int>(value);
      continue;
    }
    return MakeError(ErrorCode::kParse, "{}:{}: unexpected header line '{}' (not a Moving AI map?)",
                     source, i + 1, lines[i]);
  }
  if (!saw_map || width <= 0 || height <= 0) {
    return MakeError(ErrorCode::kParse,
                     "{}: missing 'height', 'width' or 'map' header (not a Moving AI map?)",
                     source);
  }
  if (auto cells =
          CheckedRasterSize(width, height, "map", limits::kMaxMapSideCells, limits::kMaxMapCells);
      !cells) {
    return MakeError(ErrorCode::kParse, "{}: {}", source, cells.error().message);
  }
  if (lines.size() < i + static_cast<std::size_t>(height)) {
    return MakeError(ErrorCode::kParse, "{}: expected {} map rows, found {}", source, height,
                     lines.size() - i);
  }
  mapping::GridGeometry geometry;
  geometry.width = width;
  geometry.height = height;
  geometry.resolution_m = 1.0;
  mapping::OccupancyGrid grid(geometry, mapping::CellState::kOccupied);
  for (int y = 0; y < height; ++y) {
    const std::string& row = lines[i + static_cast<std::size_t>(y)];
    if (static_cast<int>(row.size()) < width) {
      return MakeError(ErrorCode::kParse, "{}:{}: map row has {} characters, expected {}", source,
                       i + y + 1, row.size(), width);
    }
    for (int x = 0; x < width; ++x) {
      const char c = row[static_cast<std::size_t>(x)];
      const bool passable = c == '.' || c == 'G' || c == 'S';
      grid.set(x, height - 1 - y,
               passable ? mapping::CellState::kFree : mapping::CellState::kOccupied);
    }
  }
  return grid;
}

Expected<mapping::OccupancyGrid> LoadMovingAiMap(const std::string& path) {
  auto text = ReadFile(path);
  if (!text) return tl::unexpected(text.error());
  return ParseMovingAiMap(*text, path);
}

Expected<std::vector<ScenarioQuery>> ParseMovingAiScenarios(const std::string& text,
                                                            const std::string& source) {
  const std::vector<std::string> lines = SplitLines(text);
  std::vector<ScenarioQuery> out;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    if (line.empty()) continue;
    if (i == 0 && line.rfind("version", 0) == 0) continue;
    std::istringstream in(line);
    ScenarioQuery q;
    if (!(in >> q.bucket >> q.map >> q.map_width >> q.map_height >> q.start_x >> q.start_y >>
          q.goal_x >> q.goal_y >> q.reference_length) ||
        !std::isfinite(q.reference_length)) {
      return MakeError(ErrorCode::kParse,
                       "{}:{}: expected 'bucket map width height sx sy gx gy length', got '{}'",
                       source, i + 1, line);
    }
    if (q.map_width <= 0 || q.map_height <= 0 || q.start_x < 0 || q.start_y < 0 || q.goal_x < 0 ||
        q.goal_y < 0 || q.start_x > q.map_width || q.goal_x > q.map_width ||
        q.start_y > q.map_height || q.goal_y > q.map_height) {
      return MakeError(ErrorCode::kParse, "{}:{}: coordinates outside the {} x {} map: '{}'",
                       source, i + 1, q.map_width, q.map_height, line);
    }
    out.push_back(std::move(q));
  }
  return out;
}

Expected<std::vector<ScenarioQuery>> LoadMovingAiScenarios(const std::string& path) {
  auto text = ReadFile(path);
  if (!text) return tl::unexpected(text.error());
  return ParseMovingAiScenarios(*text, path);
}

}  // namespace floornav::planning
