// The error convention: expected runtime failures are values, bugs abort (see check.h).
//
// Every fallible function returns Expected<T> (tl::expected<T, Error>). An Error carries an
// enumerated code, which callers branch on, and a readable one-line message, which users see.
#pragma once

#include <fmt/format.h>

#include <string>
#include <string_view>
#include <tl/expected.hpp>
#include <utility>

namespace floornav {

enum class ErrorCode {
  kInvalidArgument,  // a value the caller passed is out of its domain (NaN, negative size, ...)
  kUsage,            // a command-line usage error (exit code 2)
  kNotFound,         // a file, device or named item does not exist
  kIo,               // reading or writing failed
  kParse,            // malformed file content
  kConfig,           // a configuration key is unknown, mistyped or out of range
  kUnsupported,      // valid input that floornav does not handle (said, never ignored)
  kNotConverged,     // an iterative fit did not converge
  kIllPosed,         // the data cannot determine the answer (degenerate views, no corners)
  kNoPath,           // no path exists between start and goal
  kStartBlocked,     // the start lies inside an obstacle
  kGoalBlocked,      // the goal lies inside an obstacle
  kOutOfMap,         // a coordinate lies outside the map
  kTimeout,          // a device or search ran out of time
  kProtocol,         // a device spoke garbage or broke its protocol
  kNotLocalized,     // localization found no confident answer
  kInternal,         // should not happen; reported rather than crashing
};

std::string_view ToString(ErrorCode code);

struct Error {
  ErrorCode code = ErrorCode::kInternal;
  std::string message;

  // "parse: map.yaml:3: expected a number" style, for logs and the CLI.
  std::string ToString() const;
};

template <class T>
using Expected = tl::expected<T, Error>;

inline tl::unexpected<Error> MakeError(ErrorCode code, std::string message) {
  return tl::unexpected<Error>(Error{code, std::move(message)});
}

template <class... Args>
tl::unexpected<Error> MakeError(ErrorCode code, fmt::format_string<Args...> format,
                                Args&&... args) {
  return tl::unexpected<Error>(Error{code, fmt::format(format, std::forward<Args>(args)...)});
}

// Prefixes context to an error: Annotate(e, "loading camera.yaml").
inline Error Annotate(Error error, std::string_view context) {
  error.message = fmt::format("{}: {}", context, error.message);
  return error;
}

}  // namespace floornav
