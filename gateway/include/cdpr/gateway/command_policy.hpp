#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "cdpr/gateway/identity.hpp"
#include "cdpr/gateway/operator_command.hpp"

namespace cdpr::gateway {

// Who may send what:
//   e-stop                                   every authenticated client (valid token, any role)
//   safety reset                             maintainer
//   teleop, magnets, programs, move-to, I/O  operator, maintainer
// Returns the refusal text, or nullopt when `identity` may send `payload`.
[[nodiscard]] std::optional<std::string> authorization_refusal(const Identity& identity,
                                                               const OperatorCommandPayload& payload);

struct CommandLimits {
  std::size_t max_program_text_bytes = 1024 * 1024; // [B]
  std::size_t max_program_name_bytes = 256;         // [B]
  std::size_t magnet_index_limit = 64;              // indices must be below this
};

// Content checks independent of the cell: enums set, twist of 6 finite values in [-1, 1], sizes,
// finite unit-quaternion move-to targets. Returns the refusal text, or nullopt when valid.
[[nodiscard]] std::optional<std::string> validation_refusal(const OperatorCommandPayload& payload,
                                                            const CommandLimits& limits);

} // namespace cdpr::gateway
