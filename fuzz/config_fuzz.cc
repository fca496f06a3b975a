// The config file and --set: lines starting with "--set " are overrides, the rest is the file.
#include <sstream>

#include "floornav/app/config.h"
#include "floornav/core/check.h"
#include "floornav/core/config.h"
#include "fuzz_entries.h"

namespace floornav::fuzz {

int FuzzConfig(const std::uint8_t* data, std::size_t size) {
  std::istringstream in{std::string(AsText(data, size))};
  std::string line, file;
  std::vector<std::string> sets;
  while (std::getline(in, line)) {
    if (line.rfind("--set ", 0) == 0) {
      sets.push_back(line.substr(6));
    } else {
      file += line + "\n";
    }
  }
  auto root = config::ParseYaml(file, "fuzz.yaml");
  if (!root) return 0;
  YAML::Node tree = root->IsNull() ? YAML::Node(YAML::NodeType::Map) : *root;
  for (const auto& s : sets) {
    if (!config::ApplySet(tree, s)) return 0;
  }
  auto loaded = config::DecodeYaml<app::FloornavConfig>(tree, "fuzz.yaml");
  if (!loaded) return 0;
  // print-config's output is a config file that loads.
  auto dumped = config::ParseYaml(config::DumpYaml(*loaded), "dumped.yaml");
  FLOORNAV_CHECK(dumped.has_value());
  FLOORNAV_CHECK(config::DecodeYaml<app::FloornavConfig>(*dumped, "dumped.yaml").has_value());
  return 0;
}

}  // namespace floornav::fuzz
