#include "cdpr/runtime/dds/publisher.hpp"

#include <dds/dds.h>

#include "cdpr/runtime/dds/dds_error.hpp"
#include "cdpr/runtime/dds/participant.hpp"
#include "cdpr/runtime/dds/qos.hpp"

namespace cdpr::runtime::dds {

Publisher::Publisher(const Participant& participant, std::string_view partition)
    : participant_(participant.handle()), partition_(partition) {
  Qos qos;
  qos.partition(partition_);
  entity_ = Entity(check(dds_create_publisher(participant_, qos.native(), nullptr),
                         "create publisher for partition \"" + partition_ + "\""));
}

}  // namespace cdpr::runtime::dds
