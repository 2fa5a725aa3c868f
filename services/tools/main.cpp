// cdpr: offline tools for cable-driven parallel robot cells (models, tension distribution,
// workspace, G-code, calibration, ...). `cdpr --help` lists the subcommands.

#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "cli_support.hpp"
#include "command_registry.hpp"

int main(int argc, char** argv) {
  CLI::App app{"cdpr: offline tools for cable-driven parallel robot cells"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("cdpr ") + CDPR_TOOL_VERSION);
  for (const auto& command : cdpr::tools::registered_commands()) {
    CLI::App* sub = app.add_subcommand(command.name, command.description);
    command.setup(*sub);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const cdpr::tools::CommandFailure& e) {
    std::fprintf(stderr, "cdpr: %s\n", e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cdpr: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
