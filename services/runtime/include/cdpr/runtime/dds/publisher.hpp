#pragma once
// Publisher: groups the writers of one DDS partition. The product names partitions after the cell
// ("romp", "rowc") so several cells can share a domain; "" is the default partition.

#include <string>
#include <string_view>

#include "cdpr/runtime/dds/entity.hpp"

namespace cdpr::runtime::dds {

class Participant;

class Publisher {
 public:
  Publisher(const Participant& participant, std::string_view partition);

  [[nodiscard]] EntityHandle handle() const noexcept { return entity_.handle(); }
  [[nodiscard]] EntityHandle participant() const noexcept { return participant_; }
  [[nodiscard]] const std::string& partition() const noexcept { return partition_; }

 private:
  EntityHandle participant_;
  Entity entity_;
  std::string partition_;
};

}  // namespace cdpr::runtime::dds
