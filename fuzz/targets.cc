#include "fuzz_entries.h"

namespace floornav::fuzz {

std::span<const Target> Targets() {
  static const Target kTargets[] = {
      {"map_yaml", FuzzMapYaml},
      {"map_image", FuzzMapImage},
      {"camera_file", FuzzCameraFile},
      {"intrinsics", FuzzIntrinsics},
      {"world_yaml", FuzzWorldYaml},
      {"views_csv", FuzzViewsCsv},
      {"moving_ai_map", FuzzMovingAiMap},
      {"moving_ai_scen", FuzzMovingAiScen},
      {"votes", FuzzVotes},
      {"config", FuzzConfig},
      {"p2os_stream", FuzzP2osStream},
      {"web_request", FuzzWebRequest},
      {"recording", FuzzRecording},
      {"mcap", FuzzMcap},
      {"foxglove_ws", FuzzFoxgloveWs},
  };
  return kTargets;
}

}  // namespace floornav::fuzz
