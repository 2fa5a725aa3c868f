#include "cdpr/gateway/gateway_options.hpp"

#include <arpa/inet.h>

#include <array>
#include <boost/asio/ip/address.hpp>
#include <cstring>
#include <stdexcept>
#include <string>

namespace cdpr::gateway {

void validate(const GatewayOptions& options) {
  if (options.bind_address.empty()) {
    throw std::invalid_argument("gateway options: bind_address is empty, expected an IP address");
  }
  boost::system::error_code address_error;
  const auto address = boost::asio::ip::make_address(options.bind_address, address_error);
  if (address_error) {
    throw std::invalid_argument("gateway options: bind_address = '" + options.bind_address +
                                "' is not an IP address");
  }
  if (!options.tls && !address.is_loopback() && !options.allow_plaintext) {
    throw std::invalid_argument("gateway options: plain HTTP/WebSocket on " + options.bind_address +
                                " (not a loopback address) refused: give --tls-cert and --tls-key, or "
                                "--allow-plaintext on a network you trust");
  }
  if (options.tls && (options.tls->certificate.empty() || options.tls->private_key.empty())) {
    throw std::invalid_argument("gateway options: TLS needs both a certificate (--tls-cert) and a key (--tls-key)");
  }
  if (options.session_lifetime.count() < 1 || options.session_lifetime.count() > 7 * 24 * 3600) {
    throw std::invalid_argument("gateway options: session_lifetime = " +
                                std::to_string(options.session_lifetime.count()) +
                                " s, expected 1 s to 7 days");
  }
  if (options.max_login_sessions < 1) {
    throw std::invalid_argument("gateway options: max_login_sessions = 0, expected >= 1");
  }
  if (!(options.login_limits.burst >= 1.0) || !(options.login_limits.rate > 0.0) ||
      options.login_limits.max_addresses < 1) {
    throw std::invalid_argument("gateway options: login limits need burst >= 1, rate > 0 and max_addresses >= 1");
  }
  for (const auto& origin : options.allowed_origins) {
    if (!(origin.starts_with("http://") || origin.starts_with("https://")) || origin.ends_with("/")) {
      throw std::invalid_argument("gateway options: allowed origin '" + origin +
                                  "' must be scheme://host[:port] (http or https, no path)");
    }
  }
  if (options.audit && (options.audit->file.empty() || options.audit->max_file_bytes < 4096 ||
                        options.audit->max_files < 1 || options.audit->max_files > 100)) {
    throw std::invalid_argument("gateway options: audit log needs a file, max_file_bytes >= 4096 and 1 to 100 "
                                "rotated files");
  }
  if (!(options.snapshot_rate >= 1.0 && options.snapshot_rate <= 100.0)) {
    throw std::invalid_argument("gateway options: snapshot_rate = " + std::to_string(options.snapshot_rate) +
                                " Hz, expected 1 to 100 Hz");
  }
  if (options.io_threads < 1 || options.io_threads > 16) {
    throw std::invalid_argument("gateway options: io_threads = " + std::to_string(options.io_threads) +
                                ", expected 1 to 16");
  }
  if (options.teleop_lease_timeout.count() < 50 || options.teleop_lease_timeout.count() > 5000) {
    throw std::invalid_argument("gateway options: teleop_lease_timeout = " +
                                std::to_string(options.teleop_lease_timeout.count()) +
                                " ms, expected 50 to 5000 ms");
  }
  const auto& limits = options.limits;
  if (limits.max_text_message_bytes < 1024) {
    throw std::invalid_argument("gateway options: max_text_message_bytes = " +
                                std::to_string(limits.max_text_message_bytes) + ", expected >= 1024");
  }
  if (limits.max_binary_message_bytes < options.command_limits.max_program_text_bytes) {
    throw std::invalid_argument("gateway options: max_binary_message_bytes = " +
                                std::to_string(limits.max_binary_message_bytes) +
                                ", expected >= max_program_text_bytes (" +
                                std::to_string(options.command_limits.max_program_text_bytes) + ")");
  }
  if (!(limits.message_rate > 0.0) || !(limits.message_burst >= 1.0) || !(limits.byte_rate > 0.0) ||
      !(limits.byte_burst >= static_cast<double>(limits.max_binary_message_bytes))) {
    throw std::invalid_argument("gateway options: rate limits must be positive and byte_burst >= "
                                "max_binary_message_bytes (" +
                                std::to_string(limits.max_binary_message_bytes) + ")");
  }
  if (limits.max_send_queue_bytes < 64 * 1024) {
    throw std::invalid_argument("gateway options: max_send_queue_bytes = " +
                                std::to_string(limits.max_send_queue_bytes) + ", expected >= 65536");
  }
  if (limits.max_clients < 1) {
    throw std::invalid_argument("gateway options: max_clients = 0, expected >= 1");
  }
}

bool is_loopback_address(const std::string& address) {
  if (address == "localhost") return true;
  std::array<unsigned char, 16> bytes{};
  if (inet_pton(AF_INET, address.c_str(), bytes.data()) == 1) return bytes[0] == 127;
  if (inet_pton(AF_INET6, address.c_str(), bytes.data()) == 1) {
    constexpr std::array<unsigned char, 16> loopback{0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1};
    constexpr std::array<unsigned char, 12> mapped{0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff};
    if (bytes == loopback) return true;
    return std::memcmp(bytes.data(), mapped.data(), mapped.size()) == 0 && bytes[12] == 127;
  }
  return false;
}

void require_tokens_off_loopback(const GatewayOptions& options, bool have_tokens) {
  if (have_tokens || is_loopback_address(options.bind_address)) return;
  throw std::invalid_argument("gateway options: --bind " + options.bind_address +
                              " is not a loopback address, so a token is mandatory: give --tokens FILE (lines "
                              "'role name token') or $CDPR_GATEWAY_TOKENS, or bind 127.0.0.1"
                              + std::string(options.allow_anonymous_viewers ? " (--allow-anonymous-viewers does not "
                                                                              "replace the tokens off loopback)"
                                                                            : ""));
}

} // namespace cdpr::gateway
