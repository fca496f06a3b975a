// Checked numeric conversions for values read from outside: a double becomes an int only when
// it is finite and within a stated limit, and size products cannot overflow. Each failure is a
// kInvalidArgument naming the field and the limit, for the caller to prefix with its file.
#pragma once

#include <cmath>
#include <cstddef>
#include <string_view>

#include "floornav/core/error.h"

namespace floornav {

// Truncates `value` toward zero after checking it is finite and |value| <= limit.
inline Expected<int> CheckedToInt(double value, std::string_view field, int limit) {
  if (!std::isfinite(value) || std::abs(value) > static_cast<double>(limit)) {
    return MakeError(ErrorCode::kInvalidArgument, "{} = {} is outside the limit of +-{}", field,
                     value, limit);
  }
  return static_cast<int>(value);
}

// a * b, refused when it overflows or exceeds `limit`.
inline Expected<std::size_t> CheckedMultiply(std::size_t a, std::size_t b, std::string_view field,
                                             std::size_t limit) {
  std::size_t product = 0;
  if (__builtin_mul_overflow(a, b, &product) || product > limit) {
    return MakeError(ErrorCode::kInvalidArgument, "{} = {} x {} exceeds the limit of {}", field, a,
                     b, limit);
  }
  return product;
}

// The pixel or cell count of a cols x rows raster: each side in 1..max_side, the product at
// most max_count. `what` names the raster ("image", "map").
inline Expected<std::size_t> CheckedRasterSize(long long cols, long long rows,
                                               std::string_view what, long long max_side,
                                               std::size_t max_count) {
  if (cols <= 0 || rows <= 0 || cols > max_side || rows > max_side) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "{} size {} x {} is outside the limit of 1..{} per side", what, cols, rows,
                     max_side);
  }
  return CheckedMultiply(static_cast<std::size_t>(cols), static_cast<std::size_t>(rows),
                         fmt::format("{} area", what), max_count);
}

// |value| <= limit and finite (coordinates, magnitudes).
inline Expected<void> CheckedMagnitude(double value, std::string_view field, double limit) {
  if (!std::isfinite(value) || std::abs(value) > limit) {
    return MakeError(ErrorCode::kInvalidArgument, "{} = {} is outside the limit of +-{}", field,
                     value, limit);
  }
  return {};
}

}  // namespace floornav
