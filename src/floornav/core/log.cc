#include "floornav/core/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>

namespace floornav {

void InitLogging() {
  auto logger = spdlog::stderr_color_mt("floornav");
  logger->set_pattern("%^[%l]%$ %v");
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::warn);
}

Expected<void> SetLogLevel(std::string_view level) {
  const auto parsed = spdlog::level::from_str(std::string(level));
  if (parsed == spdlog::level::off && level != "off") {
    return MakeError(ErrorCode::kUsage,
                     "unknown log level '{}' (use trace, debug, info, warn, error or off)", level);
  }
  spdlog::set_level(parsed);
  return {};
}

}  // namespace floornav
