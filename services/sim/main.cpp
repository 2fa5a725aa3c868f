// cdpr-sim: the digital twin of the cell hardware behind the product's DDS topics.
// Everything but the command line lives in cdpr::sim_service (cdpr/sim/sim_service.hpp).
//
// Exit codes: 0 clean stop, 1 stopped after a FAULT, 2 bad command line, 3 configuration error.

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <exception>
#include <stdexcept>
#include <utility>

#include "cdpr/runtime/service/logging.hpp"
#include "cdpr/sim/sim_service.hpp"

int main(int argc, char** argv) {
  cdpr::sim::SimOptions options;
  CLI::App app{"cdpr-sim: digital twin of the cell hardware (drives, cables, platform, sensors, I/O)"};
  cdpr::sim::add_sim_options(app, options);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    const int code = app.exit(error);
    return code == 0 ? 0 : 2;
  } catch (const std::invalid_argument& error) {  // option callbacks (e.g. --start-pose)
    std::fprintf(stderr, "cdpr-sim: %s\n", error.what());
    return 2;
  }
  try {
    cdpr::runtime::setup_logging(cdpr::runtime::logging_options("sim", options.service));
    cdpr::sim::SimServiceSettings settings;
    settings.options = options;
    cdpr::sim::SimService sim(std::move(settings));
    return sim.run();
  } catch (const std::exception& error) {
    spdlog::critical("cdpr-sim: {}", error.what());
    return 3;
  }
}
