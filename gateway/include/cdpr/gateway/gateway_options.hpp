#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "cdpr/gateway/command_policy.hpp"

namespace cdpr::gateway {

// Per-client bounds. A client exceeding a message-size or rate bound is closed; one whose send
// queue overflows (it does not read fast enough) is dropped. Other clients are not affected.
struct ClientLimits {
  std::size_t max_text_message_bytes = 64 * 1024;            // [B] JSON messages
  std::size_t max_binary_message_bytes = 1024 * 1024 + 4096; // [B] client message frames (programs)
  double message_rate = 100.0;                               // [1/s] sustained incoming messages
  double message_burst = 200.0;                              // [1] bucket size
  double byte_rate = 2.0 * 1024 * 1024;                      // [B/s] sustained incoming bytes
  double byte_burst = 4.0 * 1024 * 1024;                     // [B] bucket size
  std::size_t max_send_queue_bytes = 4 * 1024 * 1024;        // [B] queued outgoing data
  std::size_t max_clients = 32;                              // further upgrades get 503
};

// HTTPS / WSS on the gateway port (PEM files). TLS 1.2 and newer only.
struct TlsOptions {
  std::filesystem::path certificate;              // server certificate chain (leaf first)
  std::filesystem::path private_key;              // its key (unencrypted PEM)
  std::optional<std::filesystem::path> client_ca; // given: clients must present a certificate it signed
};

// Failed logins (wrong token, on the WebSocket or POST /api/session) per client address: a bucket
// of `burst` failures refilled at `rate`; while it is empty every login from that address gets 429.
struct LoginLimits {
  double burst = 10.0;       // [1] failures allowed at once
  double rate = 0.2;         // [1/s] failures forgiven per second (one every 5 s)
  std::size_t max_addresses = 4096; // tracked addresses at most (the fullest buckets are forgotten first)
};

// The append-only audit trail of operator commands and refusals (JSON lines, see audit_log.hpp).
struct AuditOptions {
  std::filesystem::path file;
  std::size_t max_file_bytes = 16 * 1024 * 1024; // [B] rotated (file.1, file.2, ...) past this
  std::size_t max_files = 8;                     // rotated files kept besides the current one
};

struct GatewayOptions {
  std::string bind_address = "127.0.0.1";
  std::uint16_t port = 8765;                   // 0 picks a free port (see GatewayServer::port())
  std::optional<std::filesystem::path> hmi_dir; // static files; without it HTTP answers 404
  bool allow_anonymous_viewers = false;
  double snapshot_rate = 50.0;                  // [Hz] /cell/snapshot fan-out, 1..100
  std::size_t io_threads = 2;                   // network threads, 1..16
  std::chrono::milliseconds teleop_lease_timeout{250}; // stale teleop input releases the lease
  std::chrono::seconds http_timeout{30};        // reading an HTTP request / the WebSocket handshake
  ClientLimits limits;
  CommandLimits command_limits;
  std::string server_name = "cdpr-gateway";     // serverInfo name
  std::optional<TlsOptions> tls;                // none: plain HTTP / WebSocket
  bool allow_plaintext = false;                 // plain HTTP on an address other than loopback
  std::vector<std::string> allowed_origins;     // besides the gateway's own ("https://panel:8765")
  std::chrono::seconds session_lifetime{8 * 3600}; // login session (cookie) lifetime, 1 s to 7 days; its
                                                   // WebSocket connections are closed when it ends
  std::size_t max_login_sessions = 256;         // the oldest session ends when a new one exceeds this
  LoginLimits login_limits;
  std::optional<AuditOptions> audit;            // none: commands are only logged
};

// Throws std::invalid_argument naming the option, its value and the allowed range. Plain HTTP on
// an address other than loopback is refused unless `allow_plaintext`.
void validate(const GatewayOptions& options);

// True for an IPv4 address in 127.0.0.0/8, the IPv6 ::1 (also as ::ffff:127.x.y.z) and "localhost".
[[nodiscard]] bool is_loopback_address(const std::string& address);

// Reachable from other machines means authenticated: when bind_address is not a loopback address
// the gateway needs tokens (`have_tokens`: a token file or $CDPR_GATEWAY_TOKENS with at least one
// token), whatever allow_anonymous_viewers says. Throws std::invalid_argument naming the address.
void require_tokens_off_loopback(const GatewayOptions& options, bool have_tokens);

} // namespace cdpr::gateway
