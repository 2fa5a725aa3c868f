#pragma once

#include <functional>
#include <memory>

#include "cdpr/gateway/cell_bridge.hpp"

namespace cdpr::gateway {

// Creates the bridge the gateway runs with, after the command line has been parsed.
using CellBridgeFactory = std::function<std::unique_ptr<CellBridge>()>;

// The cdpr-gateway command line: parses options (see --help), loads tokens, runs the server until
// SIGINT/SIGTERM. Returns the process exit code (0 on a clean shutdown, 1 on a configuration or
// start error, CLI11's code on a usage error).
int run_gateway_app(int argc, char** argv, const CellBridgeFactory& make_bridge);

} // namespace cdpr::gateway
