#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>

#include "floornav/app/command.h"
#include "floornav/core/log.h"

namespace floornav::app {

std::vector<CommandInfo>& CommandRegistry() {
  static std::vector<CommandInfo> registry;
  return registry;
}

namespace {
int g_exit_status = 0;
}  // namespace

void SetExitStatus(int status) { g_exit_status = status; }

int RunCli(int argc, char** argv) {
  InitLogging();
  CLI::App app{
      "floornav: indoor navigation from one floor-looking camera and a sonar ring "
      "(Gini & Marchi 2002)",
      "floornav"};
  app.require_subcommand(1);
  app.fallthrough();
  app.set_version_flag("--version", "floornav 0.1.0");
  GlobalOptions globals;
  app.add_option("--config", globals.config_file, "YAML configuration file (see print-config)");
  app.add_option("--set", globals.sets, "override one option: --set section.key=value")
      ->type_name("KEY=VALUE");
  app.add_flag("--json", globals.json, "print machine-readable JSON on stdout");
  app.add_option("--log-level", globals.log_level, "trace, debug, info, warn, error or off")
      ->default_val("warn");

  auto& registry = CommandRegistry();
  std::sort(registry.begin(), registry.end(),
            [](const CommandInfo& a, const CommandInfo& b) { return a.name < b.name; });
  std::vector<std::pair<CLI::App*, CommandRun>> runs;
  for (const auto& info : registry) {
    CLI::App* cmd = app.add_subcommand(info.name, info.description);
    runs.emplace_back(cmd, info.setup(*cmd));
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "floornav: " << e.what() << "\n";
    std::cerr << "Run 'floornav --help' (or 'floornav COMMAND --help') for usage.\n";
    return 2;
  }
  if (auto ok = SetLogLevel(globals.log_level); !ok) {
    std::cerr << "floornav: " << ok.error().message << "\n";
    return 2;
  }
  for (auto& [cmd, run] : runs) {
    if (!cmd->parsed()) continue;
    Expected<void> result;
    try {
      result = run(globals);
    } catch (const std::exception& e) {
      // Exceptions never cross a module line by design; this is the last line of defence.
      result = MakeError(ErrorCode::kInternal, "unexpected exception: {}", e.what());
    }
    if (result) return g_exit_status;
    std::cerr << "floornav " << cmd->get_name() << ": error: " << result.error().message << "\n";
    return result.error().code == ErrorCode::kUsage ? 2 : 1;
  }
  return 2;
}

}  // namespace floornav::app
