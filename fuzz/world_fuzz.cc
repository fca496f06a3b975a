// World YAML: decoded, bounded, then rasterised (the int conversions of RasterizeWorld).
#include <algorithm>

#include "floornav/core/check.h"
#include "floornav/core/limits.h"
#include "floornav/sim/world.h"
#include "fuzz_entries.h"

namespace floornav::fuzz {

int FuzzWorldYaml(const std::uint8_t* data, std::size_t size) {
  auto world = sim::ParseWorldYaml(std::string(AsText(data, size)), "fuzz.yaml");
  if (!world) return 0;
  FLOORNAV_CHECK(sim::CheckWorldExtent(*world).has_value());
  const double extent = std::max(world->bounds_max.x - world->bounds_min.x,
                                 world->bounds_max.y - world->bounds_min.y);
  FLOORNAV_CHECK(extent > 0 && extent <= limits::kMaxWorldExtentM);
  // A coarse raster keeps each run fast; the conversions are the same at any resolution.
  const auto grid = sim::RasterizeWorld(*world, std::max(0.05, extent / 128));
  FLOORNAV_CHECK(grid.width() > 0 && grid.height() > 0);
  return 0;
}

}  // namespace floornav::fuzz
