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
};

// Throws std::invalid_argument naming the option, its value and the allowed range.
void validate(const GatewayOptions& options);

// True for an IPv4 address in 127.0.0.0/8, the IPv6 ::1 (also as ::ffff:127.x.y.z) and "localhost".
[[nodiscard]] bool is_loopback_address(const std::string& address);

// Reachable from other machines means authenticated: when bind_address is not a loopback address
// the gateway needs tokens (`have_tokens`: a token file or $CDPR_GATEWAY_TOKENS with at least one
// token), whatever allow_anonymous_viewers says. Throws std::invalid_argument naming the address.
void require_tokens_off_loopback(const GatewayOptions& options, bool have_tokens);

} // namespace cdpr::gateway
