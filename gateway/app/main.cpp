// cdpr-gateway. With --cell it connects to the cell over DDS (cdpr::gateway_dds::DdsCellBridge);
// without it (or with --no-cell) it serves the HMI and the channels and answers every operator
// command with "cell unavailable" (UnconnectedCellBridge). Builds without DDS fall back to that.
#ifdef CDPR_GATEWAY_WITH_DDS
#include "cdpr/gateway_dds/gateway_dds_app.hpp"

int main(int argc, char** argv) { return cdpr::gateway_dds::run_gateway_dds_app(argc, argv); }
#else
#include "cdpr/gateway/gateway_app.hpp"
#include "cdpr/gateway/unconnected_cell_bridge.hpp"

int main(int argc, char** argv) {
  return cdpr::gateway::run_gateway_app(argc, argv, [] { return std::make_unique<cdpr::gateway::UnconnectedCellBridge>(); });
}
#endif
