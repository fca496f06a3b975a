#include "floornav/app/testing_cli.h"

#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "floornav/core/testing/test_support.h"

namespace floornav::app::testing {

CliResult RunFloornav(const std::string& exe, const std::string& args) {
  floornav::testing::TempDir dir;
  const std::string out = dir.File("out"), err = dir.File("err");
  const std::string command = exe + " " + args + " >" + out + " 2>" + err + " </dev/null";
  const int status = std::system(command.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadTextFile(out);
  r.err = ReadTextFile(err);
  return r;
}

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

nlohmann::json ReadJson(const std::string& path) {
  return nlohmann::json::parse(ReadTextFile(path));
}

}  // namespace floornav::app::testing
