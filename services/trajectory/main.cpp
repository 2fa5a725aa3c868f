// cdpr-trajectory: motion programs, move-to, teleop and stops of a cell
// (cdpr/trajectory_service/trajectory_service.hpp).
// Exit codes: 0 clean stop, 1 stopped after a FAULT, 2 bad command line, 3 configuration error.

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <exception>
#include <stdexcept>
#include <utility>

#include "cdpr/runtime/service/logging.hpp"
#include "cdpr/trajectory_service/trajectory_service.hpp"

int main(int argc, char** argv) {
  cdpr::trajectory_service::TrajectoryServiceOptions options;
  CLI::App app{"cdpr-trajectory: motion programs, move-to, teleop and stops of a cable-driven parallel robot cell"};
  cdpr::trajectory_service::add_trajectory_options(app, options);
  try {
    app.parse(argc, argv);
    cdpr::trajectory_service::validate_options(options);
  } catch (const CLI::ParseError& error) {
    const int code = app.exit(error);
    return code == 0 ? 0 : 2;
  } catch (const std::invalid_argument& error) {
    std::fprintf(stderr, "cdpr-trajectory: %s\n", error.what());
    return 2;
  }
  try {
    cdpr::runtime::setup_logging(cdpr::runtime::logging_options("trajectory", options.service));
    cdpr::trajectory_service::TrajectoryService service(std::move(options));
    return service.run();
  } catch (const std::exception& error) {
    spdlog::critical("cdpr-trajectory: {}", error.what());
    return 3;
  }
}
