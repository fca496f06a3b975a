#include "floornav/app/config.h"

#include "floornav/app/command.h"

namespace floornav::app {

Expected<FloornavConfig> LoadFloornavConfig(const GlobalOptions& globals) {
  return config::LoadConfig<FloornavConfig>(globals.config_file, globals.sets);
}

}  // namespace floornav::app
