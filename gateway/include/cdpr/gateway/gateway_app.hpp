#pragma once

#include <functional>
#include <memory>

#include "cdpr/gateway/cell_bridge.hpp"
#include "cdpr/gateway/gateway_options.hpp"

namespace CLI {
class App;
}

namespace cdpr::gateway {

// Creates the bridge the gateway runs with, after the command line has been parsed.
using CellBridgeFactory = std::function<std::unique_ptr<CellBridge>()>;

// How an executable extends the gateway command line (e.g. the DDS bridge: --cell, --domain ...).
struct GatewayAppHooks {
  // Registers extra options on the parser before parsing (may be empty).
  std::function<void(CLI::App&)> add_options;
  // Creates the bridge once the command line was parsed and logging set up; gets the gateway's
  // validated options (e.g. its snapshot rate). Exceptions are configuration errors (exit 1).
  std::function<std::unique_ptr<CellBridge>(const GatewayOptions&)> make_bridge;
};

// The cdpr-gateway command line: parses options (see --help), loads tokens, runs the server until
// SIGINT/SIGTERM. Returns the process exit code (0 on a clean shutdown, 1 on a configuration or
// start error, CLI11's code on a usage error).
int run_gateway_app(int argc, char** argv, const CellBridgeFactory& make_bridge);
int run_gateway_app(int argc, char** argv, const GatewayAppHooks& hooks);

} // namespace cdpr::gateway
