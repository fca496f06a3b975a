// The calibration procedure's views CSV (image, x, y, yaw per line).
#include <cmath>

#include "floornav/camera/procedure.h"
#include "floornav/core/check.h"
#include "floornav/core/limits.h"
#include "fuzz_entries.h"

namespace floornav::fuzz {

int FuzzViewsCsv(const std::uint8_t* data, std::size_t size) {
  auto rows = camera::ParseViewsCsv(AsText(data, size), "fuzz.csv");
  if (!rows) return 0;
  FLOORNAV_CHECK(!rows->empty());
  for (const auto& row : *rows) {
    FLOORNAV_CHECK(!row.image.empty());
    FLOORNAV_CHECK(std::abs(row.T_odom_base.x) <= limits::kMaxCoordinateM &&
                   std::abs(row.T_odom_base.y) <= limits::kMaxCoordinateM &&
                   std::isfinite(row.T_odom_base.yaw_rad));
  }
  return 0;
}

}  // namespace floornav::fuzz
