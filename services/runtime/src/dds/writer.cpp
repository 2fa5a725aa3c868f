#include "cdpr/runtime/dds/writer.hpp"

#include <dds/dds.h>

#include <string>
#include <thread>

#include "cdpr/runtime/dds/dds_error.hpp"
#include "cdpr/runtime/dds/publisher.hpp"
#include "listener.hpp"

namespace cdpr::runtime::dds {
namespace {

WriteResult to_write_result(dds_return_t result) noexcept {
  if (result == DDS_RETCODE_OK) return WriteResult::ok;
  if (result == DDS_RETCODE_TIMEOUT) return WriteResult::timeout;
  return WriteResult::error;
}

}  // namespace

WriterBase::WriterBase(const Publisher& publisher, const dds_topic_descriptor_t* descriptor,
                       std::string_view topic_name, const Qos& qos, WriterCallbacks callbacks)
    : callbacks_(std::make_unique<WriterCallbacks>(std::move(callbacks))),
      topic_(publisher.participant(), descriptor, topic_name, nullptr) {
  const detail::ListenerPtr listener = detail::make_writer_listener(callbacks_.get());
  writer_ = Entity(check(dds_create_writer(publisher.handle(), topic_.handle(), qos.native(), listener.get()),
                         "create writer for topic " + topic_.name() + " in partition \"" +
                             publisher.partition() + "\""));
}

WriterBase::~WriterBase() = default;
WriterBase::WriterBase(WriterBase&&) noexcept = default;

WriterBase& WriterBase::operator=(WriterBase&& other) noexcept {
  if (this != &other) {
    writer_ = std::move(other.writer_);  // deletes our writer before its callbacks go
    topic_ = std::move(other.topic_);
    callbacks_ = std::move(other.callbacks_);
  }
  return *this;
}

std::uint32_t WriterBase::matched_readers() const noexcept {
  dds_publication_matched_status_t status{};
  if (dds_get_publication_matched_status(writer_.handle(), &status) != DDS_RETCODE_OK) return 0;
  return status.current_count;
}

bool WriterBase::wait_for_readers(std::uint32_t count, std::chrono::nanoseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (matched_readers() < count) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

DeadlineMissedStatus WriterBase::deadline_missed_status() const noexcept {
  dds_offered_deadline_missed_status_t status{};
  if (dds_get_offered_deadline_missed_status(writer_.handle(), &status) != DDS_RETCODE_OK) return {};
  return {status.total_count, status.total_count_change, status.last_instance_handle};
}

bool WriterBase::wait_for_acknowledgments(std::chrono::nanoseconds timeout) const noexcept {
  const dds_duration_t relative = timeout == kInfinite ? DDS_INFINITY : static_cast<dds_duration_t>(timeout.count());
  return dds_wait_for_acks(writer_.handle(), relative) == DDS_RETCODE_OK;
}

bool WriterBase::assert_liveliness() noexcept { return dds_assert_liveliness(writer_.handle()) == DDS_RETCODE_OK; }

Qos WriterBase::qos() const {
  Qos result;
  check(dds_get_qos(writer_.handle(), result.native()), "get QoS of writer " + topic_.name());
  return result;
}

WriteResult WriterBase::write_untyped(const void* sample) noexcept {
  return to_write_result(dds_write(writer_.handle(), sample));
}

WriteResult WriterBase::write_untyped(const void* sample, std::int64_t source_timestamp_ns) noexcept {
  return to_write_result(dds_write_ts(writer_.handle(), sample, source_timestamp_ns));
}

WriteResult WriterBase::dispose_untyped(const void* key_sample) noexcept {
  return to_write_result(dds_dispose(writer_.handle(), key_sample));
}

WriteResult WriterBase::unregister_untyped(const void* key_sample) noexcept {
  return to_write_result(dds_unregister_instance(writer_.handle(), key_sample));
}

}  // namespace cdpr::runtime::dds
