#pragma once
// Entity: unique owner of one Cyclone DDS entity handle (participant, topic, publisher, reader,
// condition, waitset...). Deleting the handle deletes the entity and its children.

#include <cstdint>

namespace cdpr::runtime::dds {

// Same type as dds_entity_t (checked in entity.cpp); kept here so headers need not include dds.h.
using EntityHandle = std::int32_t;

class Entity {
 public:
  Entity() noexcept = default;
  // Takes ownership of a valid (positive) handle.
  explicit Entity(EntityHandle handle) noexcept : handle_(handle) {}
  ~Entity() { reset(); }

  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(other.release()) {}
  Entity& operator=(Entity&& other) noexcept;

  [[nodiscard]] EntityHandle handle() const noexcept { return handle_; }
  [[nodiscard]] explicit operator bool() const noexcept { return handle_ > 0; }

  // Deletes the entity now (no-op when empty). Children of a deleted parent are already gone;
  // deleting them again is harmless.
  void reset() noexcept;
  // Gives up ownership without deleting.
  [[nodiscard]] EntityHandle release() noexcept;

 private:
  EntityHandle handle_{0};
};

}  // namespace cdpr::runtime::dds
