#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace cdpr::gateway {

// What a client may do. Ordered: each role may do everything the roles before it may do.
enum class Role : std::uint8_t {
  viewer,     // reads every channel; with a token it may also send an e-stop
  operator_,  // motion, magnets, programs, teleop, I/O
  maintainer, // everything an operator may do, plus safety reset and calibration
};

[[nodiscard]] std::string_view to_string(Role role);
// "viewer", "operator" or "maintainer"; nullopt for anything else.
[[nodiscard]] std::optional<Role> parse_role(std::string_view text);

// Who is behind a WebSocket connection, fixed at the handshake.
struct Identity {
  Role role = Role::viewer;
  std::string name;           // from the token file; "anonymous" for anonymous viewers
  bool authenticated = false; // connected with a valid token
};

// Identity of the client that issued an operator command.
struct CommandIssuer {
  std::uint64_t session_id = 0; // gateway connection id, unique for the life of the process
  Identity identity;
  std::string address{}; // client IP address and port (audit trail)
};

} // namespace cdpr::gateway
