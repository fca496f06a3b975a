#include <cstdio>

#include "floornav/app/command.h"
#include "floornav/app/config.h"

namespace floornav::app {
namespace {

FLOORNAV_COMMAND(print_config, "print-config",
                 "Print the effective configuration (defaults, --config, --set)") {
  (void)cmd;
  return [](const GlobalOptions& globals) -> Expected<void> {
    auto config = LoadFloornavConfig(globals);
    if (!config) return tl::unexpected(config.error());
    std::fputs(DumpFloornavConfig(*config).c_str(), stdout);
    return {};
  };
}

}  // namespace
}  // namespace floornav::app
