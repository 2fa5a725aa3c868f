#include "cdpr/gateway/gateway_options.hpp"

#include <arpa/inet.h>

#include <array>
#include <cstring>
#include <stdexcept>
#include <string>

namespace cdpr::gateway {

void validate(const GatewayOptions& options) {
  if (options.bind_address.empty()) {
    throw std::invalid_argument("gateway options: bind_address is empty, expected an IP address");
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
