#include "cdpr/runtime/dds/topic.hpp"

#include <dds/dds.h>

#include <string>

#include "cdpr/runtime/dds/dds_error.hpp"
#include "cdpr/runtime/dds/qos.hpp"

namespace cdpr::runtime::dds {

TopicBase::TopicBase(EntityHandle participant, const dds_topic_descriptor_t* descriptor,
                     std::string_view name, const Qos* qos)
    : name_(name) {
  const dds_entity_t owner = check(dds_get_participant(participant), "find participant of topic " + name_);
  entity_ = Entity(check(dds_create_topic(owner, descriptor, name_.c_str(), qos != nullptr ? qos->native() : nullptr,
                                          nullptr),
                         "create topic " + name_));
}

}  // namespace cdpr::runtime::dds
