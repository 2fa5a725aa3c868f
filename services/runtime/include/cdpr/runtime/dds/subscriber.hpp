#pragma once
// Subscriber: groups the readers of one DDS partition (see Publisher).

#include <string>
#include <string_view>

#include "cdpr/runtime/dds/entity.hpp"

namespace cdpr::runtime::dds {

class Participant;

class Subscriber {
 public:
  Subscriber(const Participant& participant, std::string_view partition);

  [[nodiscard]] EntityHandle handle() const noexcept { return entity_.handle(); }
  [[nodiscard]] EntityHandle participant() const noexcept { return participant_; }
  [[nodiscard]] const std::string& partition() const noexcept { return partition_; }

 private:
  EntityHandle participant_;
  Entity entity_;
  std::string partition_;
};

}  // namespace cdpr::runtime::dds
