// cdpr-gateway-test-server: the cdpr-gateway command line running with SyntheticCellSource
// instead of a cell connection. Test fixture for the Node (Foxglove client) tests.
#include "cdpr/gateway/gateway_app.hpp"
#include "synthetic_cell_source.hpp"

int main(int argc, char** argv) {
  return cdpr::gateway::run_gateway_app(
      argc, argv, [] { return std::make_unique<cdpr::gateway::testing::SyntheticCellSource>(); });
}
