// cdpr-gateway. This build has no cell connection yet: it serves the HMI and the channels, and
// answers every operator command with "cell unavailable". The DDS bridge replaces
// UnconnectedCellBridge here.
#include "cdpr/gateway/gateway_app.hpp"
#include "cdpr/gateway/unconnected_cell_bridge.hpp"

int main(int argc, char** argv) {
  return cdpr::gateway::run_gateway_app(argc, argv, [] { return std::make_unique<cdpr::gateway::UnconnectedCellBridge>(); });
}
