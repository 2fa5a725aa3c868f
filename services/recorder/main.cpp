// cdpr-recorder: records a cell's DDS topics into MCAP files (cdpr/recorder/recorder_service.hpp).
// Exit codes: 0 clean stop, 1 stopped after a FAULT (I/O error), 2 bad command line,
// 3 configuration error.

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <exception>
#include <stdexcept>
#include <utility>

#include "cdpr/recorder/recorder_service.hpp"
#include "cdpr/runtime/service/logging.hpp"

int main(int argc, char** argv) {
  cdpr::recorder::RecorderOptions options;
  CLI::App app{"cdpr-recorder: records the DDS topics of a cable-driven parallel robot cell into MCAP files"};
  cdpr::recorder::add_recorder_options(app, options);
  try {
    app.parse(argc, argv);
    cdpr::recorder::validate_options(options);  // bad flags are usage errors
  } catch (const CLI::ParseError& error) {
    const int code = app.exit(error);
    return code == 0 ? 0 : 2;
  } catch (const std::invalid_argument& error) {
    std::fprintf(stderr, "cdpr-recorder: %s\n", error.what());
    return 2;
  }
  try {
    cdpr::runtime::setup_logging(cdpr::runtime::logging_options("recorder", options.service));
    cdpr::recorder::RecorderService service(std::move(options));
    return service.run();
  } catch (const std::exception& error) {
    spdlog::critical("cdpr-recorder: {}", error.what());
    return 3;
  }
}
