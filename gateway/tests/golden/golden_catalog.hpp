#pragma once

#include <google/protobuf/message.h>

#include <memory>
#include <string>
#include <vector>

// The golden Protobuf messages of tests/data/hmi: one per HMI message type, built from the example
// messages. The generator writes them, the C++ and TypeScript tests decode them.
namespace cdpr::gateway::testing {

struct GoldenMessage {
  std::string name;        // file stem: <name>.pb
  std::string topic;       // the channel it travels on
  std::string description;
  std::unique_ptr<google::protobuf::Message> message;
};

[[nodiscard]] std::vector<GoldenMessage> golden_messages();

// The manifest.json content for `messages`: name, file, topic, schemaName, description, size and
// `expected`, the message in the canonical proto3 JSON mapping (lowerCamelCase names, enums by
// name, 64-bit integers as strings, default values omitted).
[[nodiscard]] std::string golden_manifest(const std::vector<GoldenMessage>& messages);

inline constexpr const char* golden_descriptor_set_file = "hmi.fds";
inline constexpr const char* golden_manifest_file = "manifest.json";

} // namespace cdpr::gateway::testing
