#pragma once

#include "cdpr/gateway/cell_bridge.hpp"

namespace cdpr::gateway {

// The bridge of a gateway built without a cell connection (the DDS bridge is not part of this
// build yet): it publishes no data and answers every command with CommandStatus::unavailable, so
// the HMI is served and clients see the channels, but nothing can move.
class UnconnectedCellBridge final : public CellBridge {
public:
  void start(CellDataSink& sink) override;
  void stop() override;
  [[nodiscard]] CommandResult submit(const OperatorCommand& command) override;
};

} // namespace cdpr::gateway
