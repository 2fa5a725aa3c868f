#include "cdpr/runtime/dds/entity.hpp"

#include <dds/dds.h>

#include <type_traits>

namespace cdpr::runtime::dds {

static_assert(std::is_same_v<EntityHandle, dds_entity_t>, "EntityHandle must be dds_entity_t");

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    reset();
    handle_ = other.release();
  }
  return *this;
}

void Entity::reset() noexcept {
  if (handle_ > 0) {
    // ALREADY_DELETED is expected when a parent (participant) went first: nothing to do.
    (void)dds_delete(handle_);
  }
  handle_ = 0;
}

EntityHandle Entity::release() noexcept {
  const EntityHandle handle = handle_;
  handle_ = 0;
  return handle;
}

}  // namespace cdpr::runtime::dds
