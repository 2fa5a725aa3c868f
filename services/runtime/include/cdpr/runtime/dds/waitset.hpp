#pragma once
// WaitSet: blocks until one of its attached conditions triggers or a timeout elapses.
//
//   WaitSet ws(participant);
//   ws.attach(drive_states, kDriveState);   // a Reader: triggers while it holds samples
//   ws.attach(stop_guard, kStop);           // a GuardCondition
//   std::array<WaitSet::Token, 4> fired;
//   auto n = ws.wait(20ms, fired);          // tokens of the triggered conditions
//
// wait() is noexcept and allocation-free.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>

#include "cdpr/runtime/dds/entity.hpp"
#include "cdpr/runtime/dds/guard_condition.hpp"
#include "cdpr/runtime/dds/reader.hpp"

namespace cdpr::runtime::dds {

class Participant;

enum class WaitStatus : std::uint8_t { triggered, timeout, error };

struct WaitResult {
  WaitStatus status{WaitStatus::timeout};
  std::size_t count{0};  // triggered conditions (tokens written, at most the span size)
};

class WaitSet {
 public:
  using Token = std::intptr_t;

  explicit WaitSet(const Participant& participant);

  void attach(const ReaderBase& reader, Token token) { attach_entity(reader.data_condition(), token); }
  void attach(const GuardCondition& guard, Token token) { attach_entity(guard.handle(), token); }
  void detach(const ReaderBase& reader) { detach_entity(reader.data_condition()); }
  void detach(const GuardCondition& guard) { detach_entity(guard.handle()); }

  [[nodiscard]] WaitResult wait(std::chrono::nanoseconds timeout, std::span<Token> triggered) noexcept;

 private:
  void attach_entity(EntityHandle entity, Token token);
  void detach_entity(EntityHandle entity);
  Entity entity_;
};

}  // namespace cdpr::runtime::dds
