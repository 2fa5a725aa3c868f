#pragma once

#include <string>
#include <variant>

#include "cdpr/gateway/identity.hpp"
#include "cdpr/proto/hmi.pb.h"

namespace cdpr::gateway {

// One operator input, already authenticated, authorized and validated by the gateway.
using OperatorCommandPayload = std::variant<hmi::TeleopInput, hmi::MagnetCommand, hmi::ProgramCommand,
                                            hmi::SafetyCommand, hmi::IoCommand, hmi::CalibrationCommand>;

struct OperatorCommand {
  CommandIssuer issuer;
  OperatorCommandPayload payload;
};

enum class CommandStatus : std::uint8_t {
  accepted,    // handed to the cell (DDS request written)
  unavailable, // no connection to the cell; nothing was sent
  rejected,    // the bridge refused it (message says why); nothing was sent
};

struct CommandResult {
  CommandStatus status = CommandStatus::accepted;
  std::string message; // empty when accepted
};

} // namespace cdpr::gateway
