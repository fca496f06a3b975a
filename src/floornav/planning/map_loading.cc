#include "floornav/planning/map_loading.h"

#include <filesystem>

#include "floornav/mapping/map_io.h"
#include "floornav/planning/moving_ai.h"

namespace floornav::planning {

Expected<LoadedMap> LoadPlanningMap(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  LoadedMap out;
  if (ext == ".map") {
    auto grid = LoadMovingAiMap(path);
    if (!grid) return tl::unexpected(grid.error());
    out.grid = std::move(*grid);
    out.format = MapFormat::kMovingAi;
    return out;
  }
  if (ext == ".yaml" || ext == ".yml") {
    auto grid = mapping::LoadRosMap(path);
    if (!grid) return tl::unexpected(grid.error());
    out.grid = std::move(*grid);
    out.format = MapFormat::kRosYaml;
    return out;
  }
  return MakeError(ErrorCode::kUnsupported,
                   "{}: unknown map format '{}' (expected a map_server .yaml or a Moving AI .map)",
                   path, ext);
}

}  // namespace floornav::planning
