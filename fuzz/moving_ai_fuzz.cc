// Moving AI benchmark files: .map grids and .scen query lists.
#include "floornav/core/check.h"
#include "floornav/core/limits.h"
#include "floornav/planning/moving_ai.h"
#include "fuzz_entries.h"

namespace floornav::fuzz {

int FuzzMovingAiMap(const std::uint8_t* data, std::size_t size) {
  auto grid = planning::ParseMovingAiMap(std::string(AsText(data, size)), "fuzz.map");
  if (!grid) return 0;
  FLOORNAV_CHECK(grid->width() > 0 && grid->height() > 0);
  FLOORNAV_CHECK(grid->cells().size() == static_cast<std::size_t>(grid->width()) *
                                             static_cast<std::size_t>(grid->height()));
  FLOORNAV_CHECK(grid->cells().size() <= limits::kMaxMapCells);
  return 0;
}

int FuzzMovingAiScen(const std::uint8_t* data, std::size_t size) {
  auto queries = planning::ParseMovingAiScenarios(std::string(AsText(data, size)), "fuzz.scen");
  if (!queries) return 0;
  for (const auto& q : *queries) {
    FLOORNAV_CHECK(q.map_width > 0 && q.map_height > 0);
    FLOORNAV_CHECK(q.start_x >= 0 && q.start_x <= q.map_width && q.goal_y <= q.map_height);
  }
  return 0;
}

}  // namespace floornav::fuzz
