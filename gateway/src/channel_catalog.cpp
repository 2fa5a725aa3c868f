#include "cdpr/gateway/channel_catalog.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>

#include <map>
#include <mutex>
#include <set>
#include <stdexcept>

#include "cdpr/gateway/base64.hpp"
#include "cdpr/proto/hmi.pb.h"
#include "foxglove/FrameTransforms.pb.h"
#include "foxglove/Log.pb.h"
#include "foxglove/PoseInFrame.pb.h"
#include "foxglove/SceneUpdate.pb.h"

namespace cdpr::gateway {
namespace {

// Adds `file` after all of its dependencies (the order protoc --include_imports uses).
void add_with_dependencies(const google::protobuf::FileDescriptor* file, std::set<std::string>& added,
                           google::protobuf::FileDescriptorSet& set) {
  if (added.contains(file->name())) {
    return;
  }
  for (int i = 0; i < file->dependency_count(); ++i) {
    add_with_dependencies(file->dependency(i), added, set);
  }
  added.insert(file->name());
  file->CopyTo(set.add_file());
}

std::string build_descriptor_set(const google::protobuf::FileDescriptor* file) {
  google::protobuf::FileDescriptorSet set;
  std::set<std::string> added;
  add_with_dependencies(file, added, set);
  std::string bytes;
  if (!set.SerializeToString(&bytes)) {
    throw std::logic_error(file->name() + ": the FileDescriptorSet cannot be serialized");
  }
  return bytes;
}

} // namespace

const std::array<ServerChannelInfo, kServerChannelCount>& server_channels() {
  static const std::array<ServerChannelInfo, kServerChannelCount> channels{{
      {ServerChannel::snapshot, "/cell/snapshot", hmi::CellSnapshot::descriptor()},
      {ServerChannel::geometry, "/cell/geometry", hmi::CellGeometry::descriptor()},
      {ServerChannel::program, "/cell/program", hmi::ProgramText::descriptor()},
      {ServerChannel::parts, "/cell/parts", hmi::PartEvent::descriptor()},
      {ServerChannel::session, "/gateway/session", hmi::SessionState::descriptor()},
      {ServerChannel::transforms, "/tf", ::foxglove::FrameTransforms::descriptor()},
      {ServerChannel::scene, "/cell/scene", ::foxglove::SceneUpdate::descriptor()},
      {ServerChannel::pose_estimate, "/cell/pose_estimate", ::foxglove::PoseInFrame::descriptor()},
      {ServerChannel::pose_setpoint, "/cell/pose_setpoint", ::foxglove::PoseInFrame::descriptor()},
      {ServerChannel::safety, "/cell/safety", hmi::SafetyStatus::descriptor()},
      {ServerChannel::motion, "/cell/motion", hmi::MotionStatus::descriptor()},
      {ServerChannel::log, "/log", ::foxglove::Log::descriptor()},
  }};
  return channels;
}

const std::array<ClientTopicInfo, 6>& client_topics() {
  static const std::array<ClientTopicInfo, 6> topics{{
      {ClientTopic::teleop, "/operator/teleop", hmi::TeleopInput::descriptor()},
      {ClientTopic::magnets, "/operator/magnets", hmi::MagnetCommand::descriptor()},
      {ClientTopic::program, "/operator/program", hmi::ProgramCommand::descriptor()},
      {ClientTopic::safety, "/operator/safety", hmi::SafetyCommand::descriptor()},
      {ClientTopic::io, "/operator/io", hmi::IoCommand::descriptor()},
      {ClientTopic::calibration, "/operator/calibration", hmi::CalibrationCommand::descriptor()},
  }};
  return topics;
}

std::optional<ServerChannel> find_server_channel(std::uint32_t channel_id) {
  for (const auto& info : server_channels()) {
    if (static_cast<std::uint32_t>(info.channel) == channel_id) {
      return info.channel;
    }
  }
  return std::nullopt;
}

const ServerChannelInfo& server_channel_info(ServerChannel channel) {
  for (const auto& info : server_channels()) {
    if (info.channel == channel) {
      return info;
    }
  }
  throw std::logic_error("server_channel_info: unknown channel");
}

std::optional<ClientTopicInfo> find_client_topic(std::string_view topic) {
  for (const auto& info : client_topics()) {
    if (info.name == topic) {
      return info;
    }
  }
  return std::nullopt;
}

const std::string& hmi_descriptor_set() {
  static const std::string bytes = build_descriptor_set(hmi::CellSnapshot::descriptor()->file());
  return bytes;
}

const std::string& descriptor_set_base64(const google::protobuf::Descriptor& descriptor) {
  static std::mutex mutex;
  static std::map<std::string, std::string> by_file;
  const std::lock_guard lock(mutex);
  const auto [it, added] = by_file.try_emplace(descriptor.file()->name());
  if (added) {
    it->second = base64_encode(build_descriptor_set(descriptor.file()));
  }
  return it->second;
}

const std::string& hmi_descriptor_set_base64() {
  static const std::string text = base64_encode(hmi_descriptor_set());
  return text;
}

} // namespace cdpr::gateway
