#include "cdpr/runtime/dds/participant.hpp"

#include <dds/dds.h>

#include <map>
#include <mutex>
#include <string>

#include "cdpr/runtime/dds/dds_error.hpp"
#include "cdpr/runtime/dds/qos.hpp"

namespace cdpr::runtime::dds {

// Owner of a domain created with an explicit configuration. Deleting it deletes every entity of
// the domain, so it is shared by the participants of that domain and dies with the last one.
class DomainHandle {
 public:
  explicit DomainHandle(EntityHandle handle) noexcept : entity_(handle) {}

 private:
  Entity entity_;
};

namespace {

std::mutex& registry_mutex() {
  static std::mutex mutex;
  return mutex;
}

std::map<std::uint32_t, std::weak_ptr<DomainHandle>>& registry() {
  static std::map<std::uint32_t, std::weak_ptr<DomainHandle>> domains;
  return domains;
}

// The shared domain of `config`, created on first use. Null when Cyclone configures the domain
// itself (empty config) or when the domain already exists outside this registry.
std::shared_ptr<DomainHandle> acquire_domain(const DomainConfig& config) {
  if (config.config.empty()) return nullptr;
  const std::lock_guard lock(registry_mutex());
  auto& slot = registry()[config.domain_id];
  if (auto existing = slot.lock()) return existing;
  const dds_entity_t domain = dds_create_domain(config.domain_id, config.config.c_str());
  if (domain == DDS_RETCODE_PRECONDITION_NOT_MET) return nullptr;  // created implicitly before
  check(domain, "create DDS domain " + std::to_string(config.domain_id) + " with " + config.origin);
  auto created = std::make_shared<DomainHandle>(domain);
  slot = created;
  return created;
}

}  // namespace

Participant::Participant(const DomainConfig& config, std::string_view name)
    : domain_(acquire_domain(config)), domain_id_(config.domain_id), name_(name) {
  Qos qos;
  if (!name_.empty()) qos.entity_name(name_);
  entity_ = Entity(check(dds_create_participant(config.domain_id, qos.native(), nullptr),
                         "create participant on domain " + std::to_string(config.domain_id)));
}

Participant::~Participant() {
  entity_.reset();
  // Destroy the domain under the registry lock so a concurrent acquire_domain never sees a
  // half-deleted domain.
  const std::lock_guard lock(registry_mutex());
  domain_.reset();
}

Participant::Participant(Participant&&) noexcept = default;

Participant& Participant::operator=(Participant&& other) noexcept {
  if (this != &other) {
    entity_ = std::move(other.entity_);  // deletes our participant first
    {
      const std::lock_guard lock(registry_mutex());
      domain_ = std::move(other.domain_);
    }
    domain_id_ = other.domain_id_;
    name_ = std::move(other.name_);
  }
  return *this;
}

}  // namespace cdpr::runtime::dds
