#include "cdpr/runtime/dds/qos.hpp"

#include <dds/dds.h>

#include <new>
#include <string>
#include <utility>

namespace cdpr::runtime::dds {
namespace {

dds_qos_t* create_qos() {
  dds_qos_t* qos = dds_create_qos();
  if (qos == nullptr) throw std::bad_alloc();
  return qos;
}

dds_duration_t to_dds(std::chrono::nanoseconds duration) noexcept {
  return duration == kInfinite ? DDS_INFINITY : static_cast<dds_duration_t>(duration.count());
}

std::chrono::nanoseconds from_dds(dds_duration_t duration) noexcept {
  return duration == DDS_INFINITY ? kInfinite : std::chrono::nanoseconds(duration);
}

}  // namespace

Qos::Qos() : qos_(create_qos()) {}
Qos::~Qos() {
  if (qos_ != nullptr) dds_delete_qos(qos_);
}
Qos::Qos(const Qos& other) : qos_(create_qos()) { dds_copy_qos(qos_, other.qos_); }
Qos& Qos::operator=(const Qos& other) {
  if (this != &other) {
    Qos copy(other);
    std::swap(qos_, copy.qos_);
  }
  return *this;
}
Qos::Qos(Qos&& other) noexcept : qos_(std::exchange(other.qos_, nullptr)) {}
Qos& Qos::operator=(Qos&& other) noexcept {
  std::swap(qos_, other.qos_);
  return *this;
}

Qos Qos::adopt(dds_qos* qos) noexcept { return Qos(qos); }

Qos& Qos::reliable(std::chrono::nanoseconds max_blocking_time) {
  dds_qset_reliability(qos_, DDS_RELIABILITY_RELIABLE, to_dds(max_blocking_time));
  return *this;
}
Qos& Qos::best_effort() {
  dds_qset_reliability(qos_, DDS_RELIABILITY_BEST_EFFORT, 0);
  return *this;
}
Qos& Qos::volatile_durability() {
  dds_qset_durability(qos_, DDS_DURABILITY_VOLATILE);
  return *this;
}
Qos& Qos::transient_local() {
  dds_qset_durability(qos_, DDS_DURABILITY_TRANSIENT_LOCAL);
  return *this;
}
Qos& Qos::keep_last(std::int32_t depth) {
  dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, depth);
  return *this;
}
Qos& Qos::keep_all() {
  dds_qset_history(qos_, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  return *this;
}
Qos& Qos::deadline(std::chrono::nanoseconds period) {
  dds_qset_deadline(qos_, to_dds(period));
  return *this;
}
Qos& Qos::liveliness(LivelinessKind kind, std::chrono::nanoseconds lease) {
  dds_liveliness_kind_t native = DDS_LIVELINESS_AUTOMATIC;
  switch (kind) {
    case LivelinessKind::automatic: native = DDS_LIVELINESS_AUTOMATIC; break;
    case LivelinessKind::manual_by_participant: native = DDS_LIVELINESS_MANUAL_BY_PARTICIPANT; break;
    case LivelinessKind::manual_by_topic: native = DDS_LIVELINESS_MANUAL_BY_TOPIC; break;
  }
  dds_qset_liveliness(qos_, native, to_dds(lease));
  return *this;
}
Qos& Qos::lifespan(std::chrono::nanoseconds duration) {
  dds_qset_lifespan(qos_, to_dds(duration));
  return *this;
}
Qos& Qos::partition(std::string_view name) {
  const std::string copy(name);
  dds_qset_partition1(qos_, copy.c_str());
  return *this;
}
Qos& Qos::partitions(const std::vector<std::string>& names) {
  std::vector<const char*> pointers;
  pointers.reserve(names.size());
  for (const auto& name : names) pointers.push_back(name.c_str());
  dds_qset_partition(qos_, static_cast<uint32_t>(pointers.size()), pointers.data());
  return *this;
}
Qos& Qos::entity_name(std::string_view name) {
  const std::string copy(name);
  dds_qset_entity_name(qos_, copy.c_str());
  return *this;
}
Qos& Qos::merge(const Qos& other) {
  // dds_merge_qos only fills policies absent in its destination: start from `other` so that its
  // policies win, then fill in ours.
  dds_qos_t* result = create_qos();
  dds_copy_qos(result, other.qos_);
  dds_merge_qos(result, qos_);
  dds_delete_qos(qos_);
  qos_ = result;
  return *this;
}

std::optional<Reliability> Qos::reliability() const {
  dds_reliability_kind_t kind{};
  dds_duration_t blocking = 0;
  if (!dds_qget_reliability(qos_, &kind, &blocking)) return std::nullopt;
  return kind == DDS_RELIABILITY_RELIABLE ? Reliability::reliable : Reliability::best_effort;
}
std::optional<std::chrono::nanoseconds> Qos::max_blocking_time() const {
  dds_reliability_kind_t kind{};
  dds_duration_t blocking = 0;
  if (!dds_qget_reliability(qos_, &kind, &blocking)) return std::nullopt;
  return from_dds(blocking);
}
std::optional<Durability> Qos::durability() const {
  dds_durability_kind_t kind{};
  if (!dds_qget_durability(qos_, &kind)) return std::nullopt;
  return kind == DDS_DURABILITY_VOLATILE ? Durability::volatile_ : Durability::transient_local;
}
std::optional<History> Qos::history() const {
  dds_history_kind_t kind{};
  int32_t depth = 0;
  if (!dds_qget_history(qos_, &kind, &depth)) return std::nullopt;
  return kind == DDS_HISTORY_KEEP_LAST ? History{HistoryKind::keep_last, depth}
                                       : History{HistoryKind::keep_all, depth};
}
std::optional<std::chrono::nanoseconds> Qos::deadline() const {
  dds_duration_t period = 0;
  if (!dds_qget_deadline(qos_, &period)) return std::nullopt;
  return from_dds(period);
}
std::optional<Liveliness> Qos::liveliness() const {
  dds_liveliness_kind_t kind{};
  dds_duration_t lease = 0;
  if (!dds_qget_liveliness(qos_, &kind, &lease)) return std::nullopt;
  LivelinessKind ours = LivelinessKind::automatic;
  if (kind == DDS_LIVELINESS_MANUAL_BY_PARTICIPANT) ours = LivelinessKind::manual_by_participant;
  if (kind == DDS_LIVELINESS_MANUAL_BY_TOPIC) ours = LivelinessKind::manual_by_topic;
  return Liveliness{ours, from_dds(lease)};
}
std::optional<std::chrono::nanoseconds> Qos::lifespan() const {
  dds_duration_t duration = 0;
  if (!dds_qget_lifespan(qos_, &duration)) return std::nullopt;
  return from_dds(duration);
}
std::vector<std::string> Qos::partitions() const {
  uint32_t count = 0;
  char** names = nullptr;
  std::vector<std::string> result;
  if (!dds_qget_partition(qos_, &count, &names)) return result;
  for (uint32_t i = 0; i < count; ++i) {
    result.emplace_back(names[i]);
    dds_free(names[i]);
  }
  dds_free(names);
  return result;
}

}  // namespace cdpr::runtime::dds
