#include "cdpr/runtime/dds/waitset.hpp"

#include <dds/dds.h>

#include <algorithm>

#include "cdpr/runtime/dds/dds_error.hpp"
#include "cdpr/runtime/dds/participant.hpp"

namespace cdpr::runtime::dds {

static_assert(sizeof(WaitSet::Token) == sizeof(dds_attach_t), "tokens are dds_attach_t");

WaitSet::WaitSet(const Participant& participant)
    : entity_(check(dds_create_waitset(participant.handle()), "create waitset")) {}

void WaitSet::attach_entity(EntityHandle entity, Token token) {
  check(dds_waitset_attach(entity_.handle(), entity, static_cast<dds_attach_t>(token)), "attach to waitset");
}

void WaitSet::detach_entity(EntityHandle entity) {
  check(dds_waitset_detach(entity_.handle(), entity), "detach from waitset");
}

WaitResult WaitSet::wait(std::chrono::nanoseconds timeout, std::span<Token> triggered) noexcept {
  const dds_duration_t relative = timeout == kInfinite ? DDS_INFINITY : static_cast<dds_duration_t>(timeout.count());
  const dds_return_t result = dds_waitset_wait(entity_.handle(), reinterpret_cast<dds_attach_t*>(triggered.data()),
                                               triggered.size(), relative);
  if (result < 0) return {WaitStatus::error, 0};
  if (result == 0) return {WaitStatus::timeout, 0};
  return {WaitStatus::triggered, std::min(static_cast<std::size_t>(result), triggered.size())};
}

}  // namespace cdpr::runtime::dds
