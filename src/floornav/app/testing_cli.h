// Test helper: runs the floornav executable and captures its exit code, stdout and stderr.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace floornav::app::testing {

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// `args` is appended to the executable path as shell words (quote them yourself).
CliResult RunFloornav(const std::string& exe, const std::string& args);

// The whole text of a file ("" when it cannot be read), and a JSON file parsed (throws on
// malformed JSON, which fails the test).
std::string ReadTextFile(const std::string& path);
nlohmann::json ReadJson(const std::string& path);

}  // namespace floornav::app::testing
