// The CLI's subcommands register themselves: each file in app/commands/ defines one command
// with FLOORNAV_COMMAND, so adding a command is adding a file.
//
//   FLOORNAV_COMMAND(plan, "plan", "Plan the shortest path on a map") {
//     auto* args = std::make_shared<PlanArgs>() ...      // declare flags on `cmd`
//     cmd.add_option("--map", args->map, "map file")->required();
//     return [args](const GlobalOptions& g) -> Expected<void> { ... };
//   }
//
// A command returns an Error for runtime failures (exit 1) or an Error with kUsage (exit 2);
// SetExitStatus gives another status to a run that succeeded.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "floornav/core/error.h"

namespace floornav::app {

// Flags every command understands.
struct GlobalOptions {
  std::optional<std::string> config_file;  // --config
  std::vector<std::string> sets;           // --set key.path=value (repeatable)
  bool json = false;                       // --json: machine-readable stdout
  std::string log_level = "warn";          // --log-level
};

using CommandRun = std::function<Expected<void>(const GlobalOptions&)>;
using CommandSetup = std::function<CommandRun(CLI::App& cmd)>;

struct CommandInfo {
  std::string name;
  std::string description;
  CommandSetup setup;
};

std::vector<CommandInfo>& CommandRegistry();

struct CommandRegistrar {
  CommandRegistrar(std::string name, std::string description, CommandSetup setup) {
    CommandRegistry().push_back({std::move(name), std::move(description), std::move(setup)});
  }
};

// A command that did its work but has a verdict for scripts (`robot check`: the robot
// answered, a check failed) sets the exit status RunCli returns for it (default 0).
void SetExitStatus(int status);

// Runs the CLI: parses, dispatches, maps errors to exit codes (0 ok, 1 failure, 2 usage, or
// the command's SetExitStatus).
int RunCli(int argc, char** argv);

}  // namespace floornav::app

// id: a C++ identifier unique among commands; name: the subcommand as typed ("print-config").
#define FLOORNAV_COMMAND(id, name, description)                                                \
  static ::floornav::app::CommandRun floornav_setup_##id(CLI::App& cmd);                       \
  static const ::floornav::app::CommandRegistrar floornav_registrar_##id(name, description,    \
                                                                         floornav_setup_##id); \
  static ::floornav::app::CommandRun floornav_setup_##id(CLI::App& cmd)
