#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace google::protobuf {
class Descriptor;
} // namespace google::protobuf

namespace cdpr::gateway {

// The channels the gateway advertises (server -> client). The ids are stable for the life of the
// process; the gateway never unadvertises them except when it shuts down.
enum class ServerChannel : std::uint32_t {
  snapshot = 1, // /cell/snapshot
  geometry = 2, // /cell/geometry
  program = 3,  // /cell/program
  parts = 4,    // /cell/parts
  session = 5,  // /gateway/session
};

// The topics clients may publish on (client -> server).
enum class ClientTopic : std::uint8_t { teleop, magnets, program, safety, io, calibration };

struct ServerChannelInfo {
  ServerChannel channel;
  std::string_view topic;
  const google::protobuf::Descriptor* descriptor;
};

struct ClientTopicInfo {
  ClientTopic topic;
  std::string_view name;
  const google::protobuf::Descriptor* descriptor;
};

[[nodiscard]] const std::array<ServerChannelInfo, 5>& server_channels();
[[nodiscard]] const std::array<ClientTopicInfo, 6>& client_topics();

[[nodiscard]] std::optional<ServerChannel> find_server_channel(std::uint32_t channel_id);
[[nodiscard]] const ServerChannelInfo& server_channel_info(ServerChannel channel);
[[nodiscard]] std::optional<ClientTopicInfo> find_client_topic(std::string_view topic);

// Serialized google.protobuf.FileDescriptorSet holding hmi.proto and, in dependency order, every
// file it imports: the Foxglove "protobuf" schema encoding. Built once from the compiled-in schema.
[[nodiscard]] const std::string& hmi_descriptor_set();
// The same, base64-encoded, as it goes into the advertise message.
[[nodiscard]] const std::string& hmi_descriptor_set_base64();

} // namespace cdpr::gateway
