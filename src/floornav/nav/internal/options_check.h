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

// kConfig "NAME must be > 0" unless `v` is a finite positive number.
inline Expected<void> Positive(double v, const char* name) {
  if (!(v > 0) || !std::isfinite(v)) return MakeError(ErrorCode::kConfig, "{} must be > 0", name);
  return {};
}

// kConfig "NAME must be >= 0" unless `v` is a finite non-negative number.
inline Expected<void> NonNegative(double v, const char* name) {
  if (!(v >= 0) || !std::isfinite(v)) return MakeError(ErrorCode::kConfig, "{} must be >= 0", name);
  return {};
}

}  // namespace floornav::nav::detail

// Returns the error of `expr` (an Expected<void>) from the enclosing Validate.
#define FLOORNAV_NAV_TRY(expr)               \
  do {                                       \
    if (auto ok_ = (expr); !ok_) return ok_; \
  } while (false)

// The same, with the error annotated by the section name.
#define FLOORNAV_NAV_TRY_SECTION(expr, section)              \
  do {                                                       \
    if (auto ok_ = (expr); !ok_) {                           \
      return tl::unexpected(Annotate(ok_.error(), section)); \
    }                                                        \
  } while (false)
