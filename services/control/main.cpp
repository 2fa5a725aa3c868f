// cdpr-control: the real-time control loop of a cell (cdpr/control_service/control_service.hpp).
// Exit codes: 0 clean stop, 1 stopped after a FAULT, 2 bad command line, 3 configuration error.

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <exception>
#include <stdexcept>
#include <utility>

#include "cdpr/control_service/control_service.hpp"
#include "cdpr/runtime/service/logging.hpp"

int main(int argc, char** argv) {
  cdpr::control_service::ControlServiceOptions options;
  CLI::App app{"cdpr-control: the real-time control loop of a cable-driven parallel robot cell"};
  cdpr::control_service::add_control_options(app, options);
  try {
    app.parse(argc, argv);
    cdpr::control_service::validate_overrides(options);  // bad overrides are usage errors
  } catch (const CLI::ParseError& error) {
    const int code = app.exit(error);
    return code == 0 ? 0 : 2;
  } catch (const std::invalid_argument& error) {
    std::fprintf(stderr, "cdpr-control: %s\n", error.what());
    return 2;
  }
  try {
    cdpr::runtime::setup_logging(cdpr::runtime::logging_options("control", options.service));
    cdpr::control_service::ControlService service(std::move(options));
    return service.run();
  } catch (const std::exception& error) {
    spdlog::critical("cdpr-control: {}", error.what());
    return 3;
  }
}
