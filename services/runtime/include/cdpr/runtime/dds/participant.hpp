#pragma once
// Participant: the process's membership of one DDS domain. Every other entity is created from it
// (directly or through a Publisher / Subscriber). Deleting the participant deletes its children,
// so destroy readers, writers and waitsets before it (declare it first in a class).

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "cdpr/runtime/dds/domain_config.hpp"
#include "cdpr/runtime/dds/entity.hpp"

namespace cdpr::runtime::dds {

class DomainHandle;  // process-wide shared owner of an explicitly configured domain

class Participant {
 public:
  // Joins `config.domain_id`. When config.config is non-empty and the domain does not exist yet in
  // this process, the domain is created with it; later participants of the same domain share it.
  // `name` is the entity name seen by DDS tools (e.g. the service name). Throws DdsError.
  explicit Participant(const DomainConfig& config, std::string_view name = {});
  ~Participant();

  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  Participant(Participant&&) noexcept;
  Participant& operator=(Participant&&) noexcept;

  [[nodiscard]] EntityHandle handle() const noexcept { return entity_.handle(); }
  [[nodiscard]] std::uint32_t domain_id() const noexcept { return domain_id_; }
  [[nodiscard]] const std::string& name() const noexcept { return name_; }

 private:
  std::shared_ptr<DomainHandle> domain_;  // outlives entity_ (declared first)
  Entity entity_;
  std::uint32_t domain_id_{0};
  std::string name_;
};

}  // namespace cdpr::runtime::dds
