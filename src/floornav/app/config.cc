#include "floornav/app/config.h"

#include "floornav/app/command.h"

namespace floornav::app {

Expected<FloornavConfig> LoadFloornavConfig(const GlobalOptions& globals) {
  return config::LoadConfig<FloornavConfig>(globals.config_file, globals.sets);
}

eval::RunConfig MakeRunConfig(const FloornavConfig& config) {
  eval::RunConfig run;
  run.random_seed = config.random_seed;
  run.nav = nav::MakeNavigatorOptions(config.nav, config.vision, config.mapping, config.planning,
                                      config.localization);
  run.sim = config.sim;
  run.camera = config.camera;
  return run;
}

}  // namespace floornav::app
