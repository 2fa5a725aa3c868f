#pragma once
// GuardCondition: a condition the application triggers itself, e.g. to wake a WaitSet on
// shutdown. trigger() is thread-safe but NOT async-signal-safe (use SignalHandler's callback).

#include "cdpr/runtime/dds/entity.hpp"

namespace cdpr::runtime::dds {

class Participant;

class GuardCondition {
 public:
  explicit GuardCondition(const Participant& participant);

  void trigger() noexcept;
  void reset() noexcept;
  [[nodiscard]] bool triggered() const noexcept;
  [[nodiscard]] EntityHandle handle() const noexcept { return entity_.handle(); }

 private:
  Entity entity_;
};

}  // namespace cdpr::runtime::dds
