#include "floornav/core/error.h"

namespace floornav {

std::string_view ToString(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument:
      return "invalid argument";
    case ErrorCode::kUsage:
      return "usage";
    case ErrorCode::kNotFound:
      return "not found";
    case ErrorCode::kIo:
      return "i/o";
    case ErrorCode::kParse:
      return "parse";
    case ErrorCode::kConfig:
      return "config";
    case ErrorCode::kUnsupported:
      return "unsupported";
    case ErrorCode::kNotConverged:
      return "not converged";
    case ErrorCode::kIllPosed:
      return "ill-posed";
    case ErrorCode::kNoPath:
      return "no path";
    case ErrorCode::kStartBlocked:
      return "start blocked";
    case ErrorCode::kGoalBlocked:
      return "goal blocked";
    case ErrorCode::kOutOfMap:
      return "out of map";
    case ErrorCode::kTimeout:
      return "timeout";
    case ErrorCode::kProtocol:
      return "protocol";
    case ErrorCode::kNotLocalized:
      return "not localized";
    case ErrorCode::kInternal:
      return "internal";
  }
  return "unknown";
}

std::string Error::ToString() const {
  return fmt::format("{}: {}", floornav::ToString(code), message);
}

}  // namespace floornav
