#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "beast.hpp"
#include "cdpr/gateway/audit_log.hpp"
#include "cdpr/gateway/cell_data_hub.hpp"
#include "cdpr/gateway/command_router.hpp"
#include "cdpr/gateway/gateway_options.hpp"
#include "cdpr/gateway/login_sessions.hpp"
#include "cdpr/gateway/login_throttle.hpp"
#include "cdpr/gateway/static_file_resolver.hpp"
#include "cdpr/gateway/token_store.hpp"
#include "session_registry.hpp"

namespace cdpr::gateway {

// State shared by every connection of one GatewayServer. Outlives all sessions.
struct ServerContext {
  ServerContext(GatewayOptions options_in, TokenStore tokens_in, CellBridge& bridge);

  // Asks every session to send its /gateway/session state again (the teleop lease changed).
  void broadcast_session_state() const;

  // The current tokens (replaced on reload; holders keep the set they took).
  [[nodiscard]] std::shared_ptr<const TokenStore> tokens() const;
  void set_tokens(TokenStore tokens);

  // Records an event that is not an operator command (login, refused upgrade) in the audit log.
  void audit_event(std::string command, bool accepted, std::string reason, const Identity* identity,
                   const std::string& address, std::uint64_t session_id = 0) const;

  const GatewayOptions options;
  const std::unique_ptr<AuditLog> audit; // null without --audit-log; before `router`, which uses it
  CellDataHub hub;
  CommandRouter router;
  const std::optional<StaticFileResolver> files;
  const std::string advertise_message; // the advertise JSON of every server channel
  SessionRegistry sessions;
  std::atomic<std::uint64_t> next_session_id{1};
  HttpConnectionRegistry http_connections;
  std::atomic<std::uint64_t> next_http_id{1};
  LoginSessions logins;
  LoginThrottle login_throttle;
  const std::unique_ptr<net_detail::ssl::context> tls; // null: plain HTTP

private:
  mutable std::mutex tokens_mutex_;
  std::shared_ptr<const TokenStore> tokens_;
};

// The TLS server context of `options`: TLS 1.2 or newer, the certificate chain and key, and with a
// client CA, client certificates required and verified. Throws std::runtime_error naming the file.
[[nodiscard]] std::unique_ptr<net_detail::ssl::context> make_tls_context(const TlsOptions& options);

} // namespace cdpr::gateway
