// Checks shared by the nav modules' Validate functions.
#pragma once

#include <cmath>
#include <initializer_list>
#include <utility>

#include "floornav/core/error.h"

namespace floornav::nav::detail {

// kConfig "SECTION.NAME must be > 0" for the first value that is not a finite positive number.
inline Expected<void> RequirePositive(
    const char* section, std::initializer_list<std::pair<double, const char*>> values) {
  for (const auto& [v, name] : values) {
    if (!(v > 0) || !std::isfinite(v))
      return MakeError(ErrorCode::kConfig, "{}.{} must be > 0", section, name);
  }
  return {};
}

}  // namespace floornav::nav::detail
