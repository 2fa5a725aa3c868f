// cdpr-estimation: payload and pose estimation of a cell (cdpr/estimation_service/estimation_service.hpp).
// Exit codes: 0 clean stop, 1 stopped after a FAULT, 2 bad command line, 3 configuration error.

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <exception>
#include <stdexcept>
#include <utility>

#include "cdpr/estimation_service/estimation_service.hpp"
#include "cdpr/runtime/service/logging.hpp"

int main(int argc, char** argv) {
  cdpr::estimation_service::EstimationServiceOptions options;
  CLI::App app{"cdpr-estimation: payload mass, centre of mass and platform pose of a cable-driven parallel robot cell"};
  cdpr::estimation_service::add_estimation_options(app, options);
  try {
    app.parse(argc, argv);
    cdpr::estimation_service::validate_overrides(options);  // bad overrides are usage errors
  } catch (const CLI::ParseError& error) {
    const int code = app.exit(error);
    return code == 0 ? 0 : 2;
  } catch (const std::invalid_argument& error) {
    std::fprintf(stderr, "cdpr-estimation: %s\n", error.what());
    return 2;
  }
  try {
    cdpr::runtime::setup_logging(cdpr::runtime::logging_options("estimation", options.service));
    cdpr::estimation_service::EstimationService service(std::move(options));
    return service.run();
  } catch (const std::exception& error) {
    spdlog::critical("cdpr-estimation: {}", error.what());
    return 3;
  }
}
