#include "cdpr/gateway/unconnected_cell_bridge.hpp"

namespace cdpr::gateway {

void UnconnectedCellBridge::start(CellDataSink& /*sink*/) {}

void UnconnectedCellBridge::stop() {}

CommandResult UnconnectedCellBridge::submit(const OperatorCommand& /*command*/) {
  return {CommandStatus::unavailable, "no cell connection: this gateway runs without a cell bridge"};
}

} // namespace cdpr::gateway
