#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

// Encoding and decoding of the Foxglove WebSocket protocol v1 (foxglove.websocket.v1 /
// foxglove.sdk.v1). Pure functions without I/O; the sessions do the transport.
namespace cdpr::gateway::foxglove {

inline constexpr std::string_view subprotocol_websocket_v1 = "foxglove.websocket.v1";
inline constexpr std::string_view subprotocol_sdk_v1 = "foxglove.sdk.v1";

// Binary opcodes.
inline constexpr std::uint8_t server_opcode_message_data = 0x01;
inline constexpr std::uint8_t client_opcode_message_data = 0x01;
// opcode + subscription id (u32 LE) + log time (u64 LE, ns)
inline constexpr std::size_t message_data_header_size = 13;
// opcode + client channel id (u32 LE)
inline constexpr std::size_t client_message_header_size = 5;

enum class StatusLevel : std::uint8_t { info = 0, warning = 1, error = 2 };

// --- server -> client -------------------------------------------------------------------------

struct AdvertisedChannel {
  std::uint32_t id = 0;
  std::string topic;
  std::string encoding;    // "protobuf"
  std::string schema_name; // fully qualified message name
  std::string schema;      // base64 FileDescriptorSet
};

[[nodiscard]] std::string encode_server_info(std::string_view name, const std::vector<std::string>& capabilities,
                                             const std::vector<std::string>& supported_encodings,
                                             std::string_view session_id);
[[nodiscard]] std::string encode_status(StatusLevel level, std::string_view message);
[[nodiscard]] std::string encode_advertise(const std::vector<AdvertisedChannel>& channels);
[[nodiscard]] std::string encode_unadvertise(const std::vector<std::uint32_t>& channel_ids);
[[nodiscard]] std::array<std::uint8_t, message_data_header_size>
encode_message_data_header(std::uint32_t subscription_id, std::uint64_t log_time_ns);

// --- client -> server -------------------------------------------------------------------------

struct Subscription {
  std::uint32_t id = 0;
  std::uint32_t channel_id = 0;
};
struct Subscribe {
  std::vector<Subscription> subscriptions;
};
struct Unsubscribe {
  std::vector<std::uint32_t> subscription_ids;
};
struct ClientChannel {
  std::uint32_t id = 0;
  std::string topic;
  std::string encoding;
  std::string schema_name;
};
struct ClientAdvertise {
  std::vector<ClientChannel> channels;
};
struct ClientUnadvertise {
  std::vector<std::uint32_t> channel_ids;
};
// A message the client may send but that this server does not implement (its capability was not
// advertised), e.g. getParameters. Kept apart from garbage so the error names the operation.
struct UnsupportedOperation {
  std::string op;
};
// Anything that is not a well-formed client message.
struct ProtocolError {
  std::string reason;
};

using ClientTextMessage =
    std::variant<Subscribe, Unsubscribe, ClientAdvertise, ClientUnadvertise, UnsupportedOperation, ProtocolError>;

[[nodiscard]] ClientTextMessage parse_client_text(std::string_view text);

struct ClientMessageData {
  std::uint32_t channel_id = 0;
  std::span<const std::uint8_t> payload; // view into the frame
};
using ClientBinaryMessage = std::variant<ClientMessageData, ProtocolError>;

[[nodiscard]] ClientBinaryMessage parse_client_binary(std::span<const std::uint8_t> frame);

} // namespace cdpr::gateway::foxglove
