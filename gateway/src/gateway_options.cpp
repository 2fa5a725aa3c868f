#include "cdpr/gateway/gateway_options.hpp"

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

} // namespace cdpr::gateway
