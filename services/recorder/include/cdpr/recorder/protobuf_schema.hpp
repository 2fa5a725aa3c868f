#pragma once
// The MCAP schema data of a Protobuf message (MCAP "protobuf" schema encoding): the serialized
// google.protobuf.FileDescriptorSet of the message's .proto file and all of its dependencies,
// dependencies first.
#include <string>

#include <google/protobuf/descriptor.h>

namespace cdpr::recorder {

[[nodiscard]] std::string file_descriptor_set(const google::protobuf::Descriptor& message);

}  // namespace cdpr::recorder
