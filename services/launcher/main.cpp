// cdpr-launch: runs one cell as native processes (cdpr/launcher/launcher.hpp); deploy/run calls it.
// Exit codes: 0 completed, 1 not completed, 2 bad command line, 3 configuration or start-up
// failure, 4 program rejected.

#include <CLI/CLI.hpp>

#include <cstdio>
#include <stdexcept>

#include "cdpr/launcher/launcher.hpp"
#include "cdpr/runtime/service/logging.hpp"

int main(int argc, char** argv) {
  cdpr::launcher::LaunchOptions options;
  CLI::App app{"deploy/run: runs a cable-driven parallel robot cell (simulation, services, HMI) as native processes",
               "deploy/run"};
  cdpr::launcher::add_launch_options(app, options);
  try {
    app.parse(argc, argv);
    cdpr::launcher::validate(options);
  } catch (const CLI::ParseError& error) {
    const int code = app.exit(error);
    return code == 0 ? 0 : 2;
  } catch (const std::invalid_argument& error) {
    std::fprintf(stderr, "deploy/run: %s\n", error.what());
    return 2;
  }
  cdpr::runtime::LoggingOptions logging;
  logging.service_name = "launcher";
  logging.level = options.log_level;
  cdpr::runtime::setup_logging(logging);
  return cdpr::launcher::run_cell(options);
}
