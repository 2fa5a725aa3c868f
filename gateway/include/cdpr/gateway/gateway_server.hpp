#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "cdpr/gateway/cell_bridge.hpp"
#include "cdpr/gateway/gateway_options.hpp"
#include "cdpr/gateway/token_store.hpp"

namespace cdpr::gateway {

// cdpr-gateway's server: HTTP(S) static files, the login-session API and the Foxglove WebSocket
// endpoint on one port.
//
// Lifecycle: constructed (idle) -> start() (listening, bridge started, fan-out running) -> stop()
// (bridge stopped, clients closed, threads joined). stop() is idempotent and called by the
// destructor. Network and fan-out work runs on the server's own io threads; the bridge only ever
// touches the CellDataSink.
class GatewayServer {
public:
  GatewayServer(GatewayOptions options, TokenStore tokens, CellBridge& bridge);
  ~GatewayServer();
  GatewayServer(const GatewayServer&) = delete;
  GatewayServer& operator=(const GatewayServer&) = delete;

  // Binds and starts serving; throws std::runtime_error if the address cannot be bound.
  void start();
  void stop();

  // Replaces the accepted tokens (SIGHUP): login sessions and connected clients whose token no
  // longer grants the same identity end (clients are closed with 1008 "access revoked"). Thread-safe.
  void reload_tokens(TokenStore tokens);

  // The bound port (useful with port 0); valid after start().
  [[nodiscard]] std::uint16_t port() const;
  // Connected WebSocket clients.
  [[nodiscard]] std::size_t client_count() const;

private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace cdpr::gateway
