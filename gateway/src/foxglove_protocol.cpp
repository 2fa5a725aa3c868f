#include "cdpr/gateway/foxglove_protocol.hpp"

#include <nlohmann/json.hpp>

#include <limits>

namespace cdpr::gateway::foxglove {
namespace {

using nlohmann::json;

// Reads a JSON number that must be an integer in [0, 2^32).
bool read_u32(const json& object, const char* key, std::uint32_t& out) {
  const auto it = object.find(key);
  if (it == object.end() || !it->is_number_integer()) {
    return false;
  }
  if (it->is_number_unsigned()) {
    const auto value = it->get<std::uint64_t>();
    if (value > std::numeric_limits<std::uint32_t>::max()) {
      return false;
    }
    out = static_cast<std::uint32_t>(value);
    return true;
  }
  const auto value = it->get<std::int64_t>();
  if (value < 0 || value > std::int64_t{std::numeric_limits<std::uint32_t>::max()}) {
    return false;
  }
  out = static_cast<std::uint32_t>(value);
  return true;
}

bool read_string(const json& object, const char* key, std::string& out) {
  const auto it = object.find(key);
  if (it == object.end() || !it->is_string()) {
    return false;
  }
  out = it->get<std::string>();
  return true;
}

bool read_u32_array(const json& object, const char* key, std::vector<std::uint32_t>& out) {
  const auto it = object.find(key);
  if (it == object.end() || !it->is_array()) {
    return false;
  }
  for (const auto& element : *it) {
    if (!element.is_number_integer()) {
      return false;
    }
    const json wrapper = {{"value", element}};
    std::uint32_t value = 0;
    if (!read_u32(wrapper, "value", value)) {
      return false;
    }
    out.push_back(value);
  }
  return true;
}

ClientTextMessage parse_subscribe(const json& message) {
  const auto it = message.find("subscriptions");
  if (it == message.end() || !it->is_array()) {
    return ProtocolError{"subscribe: 'subscriptions' must be an array"};
  }
  Subscribe subscribe;
  for (const auto& entry : *it) {
    Subscription subscription;
    if (!entry.is_object() || !read_u32(entry, "id", subscription.id) ||
        !read_u32(entry, "channelId", subscription.channel_id)) {
      return ProtocolError{"subscribe: each subscription needs integer 'id' and 'channelId'"};
    }
    subscribe.subscriptions.push_back(subscription);
  }
  return subscribe;
}

ClientTextMessage parse_unsubscribe(const json& message) {
  Unsubscribe unsubscribe;
  if (!read_u32_array(message, "subscriptionIds", unsubscribe.subscription_ids)) {
    return ProtocolError{"unsubscribe: 'subscriptionIds' must be an array of integers"};
  }
  return unsubscribe;
}

ClientTextMessage parse_client_advertise(const json& message) {
  const auto it = message.find("channels");
  if (it == message.end() || !it->is_array()) {
    return ProtocolError{"advertise: 'channels' must be an array"};
  }
  ClientAdvertise advertise;
  for (const auto& entry : *it) {
    ClientChannel channel;
    if (!entry.is_object() || !read_u32(entry, "id", channel.id) || !read_string(entry, "topic", channel.topic) ||
        !read_string(entry, "encoding", channel.encoding)) {
      return ProtocolError{"advertise: each channel needs integer 'id', string 'topic' and 'encoding'"};
    }
    if (entry.contains("schemaName") && !read_string(entry, "schemaName", channel.schema_name)) {
      return ProtocolError{"advertise: 'schemaName' must be a string"};
    }
    advertise.channels.push_back(std::move(channel));
  }
  return advertise;
}

ClientTextMessage parse_client_unadvertise(const json& message) {
  ClientUnadvertise unadvertise;
  if (!read_u32_array(message, "channelIds", unadvertise.channel_ids)) {
    return ProtocolError{"unadvertise: 'channelIds' must be an array of integers"};
  }
  return unadvertise;
}

} // namespace

std::string encode_server_info(std::string_view name, const std::vector<std::string>& capabilities,
                               const std::vector<std::string>& supported_encodings, std::string_view session_id) {
  const json message = {
      {"op", "serverInfo"},
      {"name", name},
      {"capabilities", capabilities},
      {"supportedEncodings", supported_encodings},
      {"metadata", json::object()},
      {"sessionId", session_id},
  };
  return message.dump();
}

std::string encode_status(StatusLevel level, std::string_view message) {
  const json status = {{"op", "status"}, {"level", static_cast<int>(level)}, {"message", message}};
  // Replace invalid UTF-8 rather than throw: messages may quote client input.
  return status.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string encode_advertise(const std::vector<AdvertisedChannel>& channels) {
  json list = json::array();
  for (const auto& channel : channels) {
    list.push_back({
        {"id", channel.id},
        {"topic", channel.topic},
        {"encoding", channel.encoding},
        {"schemaName", channel.schema_name},
        {"schema", channel.schema},
        {"schemaEncoding", "protobuf"},
    });
  }
  return json{{"op", "advertise"}, {"channels", list}}.dump();
}

std::string encode_unadvertise(const std::vector<std::uint32_t>& channel_ids) {
  return json{{"op", "unadvertise"}, {"channelIds", channel_ids}}.dump();
}

std::array<std::uint8_t, message_data_header_size> encode_message_data_header(std::uint32_t subscription_id,
                                                                              std::uint64_t log_time_ns) {
  std::array<std::uint8_t, message_data_header_size> header{};
  header[0] = server_opcode_message_data;
  for (std::size_t i = 0; i < 4; ++i) {
    header[1 + i] = static_cast<std::uint8_t>((subscription_id >> (8U * i)) & 0xFFU);
  }
  for (std::size_t i = 0; i < 8; ++i) {
    header[5 + i] = static_cast<std::uint8_t>((log_time_ns >> (8U * i)) & 0xFFU);
  }
  return header;
}

ClientTextMessage parse_client_text(std::string_view text) {
  const json message = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (message.is_discarded()) {
    return ProtocolError{"malformed JSON"};
  }
  if (!message.is_object()) {
    return ProtocolError{"a message must be a JSON object"};
  }
  std::string op;
  if (!read_string(message, "op", op)) {
    return ProtocolError{"a message needs a string 'op'"};
  }
  if (op == "subscribe") {
    return parse_subscribe(message);
  }
  if (op == "unsubscribe") {
    return parse_unsubscribe(message);
  }
  if (op == "advertise") {
    return parse_client_advertise(message);
  }
  if (op == "unadvertise") {
    return parse_client_unadvertise(message);
  }
  // Operations of capabilities this server does not advertise.
  static constexpr std::string_view known_unsupported[] = {
      "getParameters", "setParameters", "subscribeParameterUpdates", "unsubscribeParameterUpdates",
      "subscribeConnectionGraph", "unsubscribeConnectionGraph", "fetchAsset"};
  for (const auto unsupported : known_unsupported) {
    if (op == unsupported) {
      return UnsupportedOperation{op};
    }
  }
  return ProtocolError{"unknown op '" + op.substr(0, 64) + "'"};
}

ClientBinaryMessage parse_client_binary(std::span<const std::uint8_t> frame) {
  if (frame.empty()) {
    return ProtocolError{"empty binary message"};
  }
  if (frame[0] != client_opcode_message_data) {
    return ProtocolError{"unsupported binary opcode " + std::to_string(frame[0])};
  }
  if (frame.size() < client_message_header_size) {
    return ProtocolError{"client message data shorter than its 5-byte header"};
  }
  std::uint32_t channel_id = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    channel_id |= std::uint32_t{frame[1 + i]} << (8U * i);
  }
  return ClientMessageData{channel_id, frame.subspan(client_message_header_size)};
}

} // namespace cdpr::gateway::foxglove
