// Logging goes through spdlog to stderr, so stdout stays for results (and --json).
#pragma once

#include <spdlog/spdlog.h>

#include <string_view>

#include "floornav/core/error.h"

namespace floornav {

// "trace", "debug", "info", "warn", "error", "off".
Expected<void> SetLogLevel(std::string_view level);
// Sends spdlog's default logger to stderr with a short pattern. Called once by the CLI.
void InitLogging();

}  // namespace floornav
