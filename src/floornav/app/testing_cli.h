// Test helper: runs the floornav executable and captures its exit code, stdout and stderr.
#pragma once

#include <string>

namespace floornav::app::testing {

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// `args` is appended to the executable path as shell words (quote them yourself).
CliResult RunFloornav(const std::string& exe, const std::string& args);

}  // namespace floornav::app::testing
