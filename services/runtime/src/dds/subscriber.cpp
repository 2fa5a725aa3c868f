#include "cdpr/runtime/dds/subscriber.hpp"

#include <dds/dds.h>

#include "cdpr/runtime/dds/dds_error.hpp"
#include "cdpr/runtime/dds/participant.hpp"
#include "cdpr/runtime/dds/qos.hpp"

namespace cdpr::runtime::dds {

Subscriber::Subscriber(const Participant& participant, std::string_view partition)
    : participant_(participant.handle()), partition_(partition) {
  Qos qos;
  qos.partition(partition_);
  entity_ = Entity(check(dds_create_subscriber(participant_, qos.native(), nullptr),
                         "create subscriber for partition \"" + partition_ + "\""));
}

}  // namespace cdpr::runtime::dds
