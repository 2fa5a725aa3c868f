#include "cdpr/gateway_dds/gateway_dds_app.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "cdpr/gateway/gateway_app.hpp"
#include "cdpr/gateway/unconnected_cell_bridge.hpp"
#include "cdpr/gateway_dds/dds_cell_bridge.hpp"

namespace cdpr::gateway_dds {

int run_gateway_dds_app(int argc, char** argv) {
  runtime::ServiceOptions service;
  bool no_cell = false;
  unsigned cell_timeout_ms = 1000;
  std::string calibration_out;
  gateway::GatewayAppHooks hooks;
  hooks.add_options = [&](CLI::App& app) {
    auto* cell = app.add_option("--cell", service.cell_file, "cell file (textproto): connect to this cell over DDS")
                     ->check(CLI::ExistingFile);
    auto* none = app.add_flag("--no-cell", no_cell, "run without a cell connection (every command: cell unavailable)");
    cell->excludes(none);
    app.add_option("--domain", service.domain_id, "DDS domain id (default: $CDPR_DOMAIN, else 0)");
    app.add_option("--partition", service.partition, "DDS partition (default: the cell name)");
    app.add_option("--cell-timeout-ms", cell_timeout_ms,
                   "no DriveState for longer than this: commands are answered 'cell unavailable' [ms]")
        ->check(CLI::Range(100U, 60000U))
        ->capture_default_str();
    app.add_option("--calibration-out", calibration_out,
                   "calibration file the HMI's manual calibration writes or updates (default: none, shown only)");
  };
  hooks.make_bridge = [&](const gateway::GatewayOptions& gateway_options) -> std::unique_ptr<gateway::CellBridge> {
    if (service.cell_file.empty()) {
      spdlog::info("gateway: {}: running without a cell connection", no_cell ? "--no-cell" : "no --cell given");
      return std::make_unique<gateway::UnconnectedCellBridge>();
    }
    DdsBridgeOptions options;
    options.service = service;
    options.snapshot_rate = gateway_options.snapshot_rate;
    options.cell_timeout = std::chrono::milliseconds(cell_timeout_ms);
    options.teleop_hold = gateway_options.teleop_lease_timeout;
    options.calibration_file = calibration_out;
    return std::make_unique<DdsCellBridge>(std::move(options));
  };
  return gateway::run_gateway_app(argc, argv, hooks);
}

}  // namespace cdpr::gateway_dds
