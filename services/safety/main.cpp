// cdpr-safety: the safety supervision of a cell (cdpr/safety_service/safety_service.hpp).
// Exit codes: 0 clean stop, 1 stopped after a FAULT, 2 bad command line, 3 configuration error.

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <exception>
#include <stdexcept>
#include <utility>

#include "cdpr/runtime/service/logging.hpp"
#include "cdpr/safety_service/safety_service.hpp"

int main(int argc, char** argv) {
  cdpr::safety_service::SafetyServiceOptions options;
  CLI::App app{"cdpr-safety: safety supervision and stop state machine of a cable-driven parallel robot cell"};
  cdpr::safety_service::add_safety_options(app, options);
  try {
    app.parse(argc, argv);
    cdpr::safety_service::validate_options(options);  // bad values are usage errors
  } catch (const CLI::ParseError& error) {
    const int code = app.exit(error);
    return code == 0 ? 0 : 2;
  } catch (const std::invalid_argument& error) {
    std::fprintf(stderr, "cdpr-safety: %s\n", error.what());
    return 2;
  }
  try {
    cdpr::runtime::setup_logging(cdpr::runtime::logging_options("safety", options.service));
    cdpr::safety_service::SafetyService service(std::move(options));
    return service.run();
  } catch (const std::exception& error) {
    spdlog::critical("cdpr-safety: {}", error.what());
    return 3;
  }
}
