#include "cdpr/recorder/protobuf_schema.hpp"

#include <set>
#include <string>

#include <google/protobuf/descriptor.pb.h>

namespace cdpr::recorder {
namespace {

void add_file(const google::protobuf::FileDescriptor& file, std::set<std::string>& seen,
              google::protobuf::FileDescriptorSet& set) {
  if (!seen.insert(file.name()).second) return;
  for (int i = 0; i < file.dependency_count(); ++i) add_file(*file.dependency(i), seen, set);
  file.CopyTo(set.add_file());
}

}  // namespace

std::string file_descriptor_set(const google::protobuf::Descriptor& message) {
  google::protobuf::FileDescriptorSet set;
  std::set<std::string> seen;
  add_file(*message.file(), seen, set);
  return set.SerializeAsString();
}

}  // namespace cdpr::recorder
