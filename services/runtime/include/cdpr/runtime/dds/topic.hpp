#pragma once
// Topic<T>: a DDS topic of an idlc-generated type, named TopicTraits<T>::default_name unless
// given another name. Creating the same topic twice in a participant is allowed (one DDS topic).

#include <string>
#include <string_view>

#include "cdpr/runtime/dds/entity.hpp"
#include "cdpr/runtime/dds/topic_traits.hpp"

namespace cdpr::runtime::dds {

class Qos;

// Untyped part, implemented in topic.cpp.
class TopicBase {
 public:
  // `participant` is a participant handle (or any entity of it). Throws DdsError.
  TopicBase(EntityHandle participant, const dds_topic_descriptor_t* descriptor, std::string_view name,
            const Qos* qos);

  [[nodiscard]] EntityHandle handle() const noexcept { return entity_.handle(); }
  [[nodiscard]] const std::string& name() const noexcept { return name_; }

 private:
  Entity entity_;
  std::string name_;
};

template <TopicType T>
class Topic : public TopicBase {
 public:
  explicit Topic(EntityHandle participant, std::string_view name = TopicTraits<T>::default_name,
                 const Qos* qos = nullptr)
      : TopicBase(participant, TopicTraits<T>::descriptor(), name, qos) {}
};

}  // namespace cdpr::runtime::dds
