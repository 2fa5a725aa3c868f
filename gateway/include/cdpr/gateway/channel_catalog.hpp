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
// Besides the HMI's own channels (cdpr.hmi.*), the cell in Foxglove's well-known schemas
// (foxglove.*, services/foxglove/include/cdpr/foxglove/cell_scene.hpp) for Foxglove's panels.
enum class ServerChannel : std::uint32_t {
  snapshot = 1,      // /cell/snapshot          cdpr.hmi.CellSnapshot
  geometry = 2,      // /cell/geometry          cdpr.hmi.CellGeometry
  program = 3,       // /cell/program           cdpr.hmi.ProgramText
  parts = 4,         // /cell/parts             cdpr.hmi.PartEvent
  session = 5,       // /gateway/session        cdpr.hmi.SessionState
  transforms = 6,    // /tf                     foxglove.FrameTransforms
  scene = 7,         // /cell/scene             foxglove.SceneUpdate
  pose_estimate = 8, // /cell/pose_estimate     foxglove.PoseInFrame
  pose_setpoint = 9, // /cell/pose_setpoint     foxglove.PoseInFrame
  safety = 10,       // /cell/safety            cdpr.hmi.SafetyStatus (state, stop category, causes)
  motion = 11,       // /cell/motion            cdpr.hmi.MotionStatus
  log = 12,          // /log                    foxglove.Log (every service's log lines, LogLine)
};
inline constexpr std::size_t kServerChannelCount = 12;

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

[[nodiscard]] const std::array<ServerChannelInfo, kServerChannelCount>& server_channels();
[[nodiscard]] const std::array<ClientTopicInfo, 6>& client_topics();

[[nodiscard]] std::optional<ServerChannel> find_server_channel(std::uint32_t channel_id);
[[nodiscard]] const ServerChannelInfo& server_channel_info(ServerChannel channel);
[[nodiscard]] std::optional<ClientTopicInfo> find_client_topic(std::string_view topic);

// Serialized google.protobuf.FileDescriptorSet holding hmi.proto and, in dependency order, every
// file it imports: the Foxglove "protobuf" schema encoding. Built once from the compiled-in schema.
[[nodiscard]] const std::string& hmi_descriptor_set();
// The same, base64-encoded, as it goes into the advertise message.
[[nodiscard]] const std::string& hmi_descriptor_set_base64();
// The base64 FileDescriptorSet of the file of `descriptor` and its imports (hmi.proto for the
// cdpr.hmi channels, foxglove/*.proto and google/protobuf/*.proto for the foxglove ones): the
// schema of the channel in the advertise message. Built once per file.
[[nodiscard]] const std::string& descriptor_set_base64(const google::protobuf::Descriptor& descriptor);

} // namespace cdpr::gateway
