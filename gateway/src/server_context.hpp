#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>

#include "cdpr/gateway/cell_data_hub.hpp"
#include "cdpr/gateway/command_router.hpp"
#include "cdpr/gateway/gateway_options.hpp"
#include "cdpr/gateway/static_file_resolver.hpp"
#include "cdpr/gateway/token_store.hpp"
#include "session_registry.hpp"

namespace cdpr::gateway {

// State shared by every connection of one GatewayServer. Outlives all sessions.
struct ServerContext {
  ServerContext(GatewayOptions options_in, TokenStore tokens_in, CellBridge& bridge);

  // Asks every session to send its /gateway/session state again (the teleop lease changed).
  void broadcast_session_state() const;

  const GatewayOptions options;
  const TokenStore tokens;
  CellDataHub hub;
  CommandRouter router;
  const std::optional<StaticFileResolver> files;
  const std::string advertise_message; // the advertise JSON of every server channel
  SessionRegistry sessions;
  std::atomic<std::uint64_t> next_session_id{1};
};

} // namespace cdpr::gateway
