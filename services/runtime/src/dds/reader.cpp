#include "cdpr/runtime/dds/reader.hpp"

#include <dds/dds.h>

#include <array>
#include <cstring>
#include <string>
#include <thread>

#include "cdpr/runtime/dds/dds_error.hpp"
#include "cdpr/runtime/dds/subscriber.hpp"
#include "listener.hpp"

namespace cdpr::runtime::dds {
namespace {

SampleInfo to_sample_info(const dds_sample_info_t& info) noexcept {
  SampleInfo result;
  result.valid = info.valid_data;
  switch (info.instance_state) {
    case DDS_IST_ALIVE: result.instance_state = InstanceState::alive; break;
    case DDS_IST_NOT_ALIVE_DISPOSED: result.instance_state = InstanceState::not_alive_disposed; break;
    case DDS_IST_NOT_ALIVE_NO_WRITERS: result.instance_state = InstanceState::not_alive_no_writers; break;
  }
  result.source_timestamp_ns = info.source_timestamp;
  result.instance_handle = info.instance_handle;
  result.publication_handle = info.publication_handle;
  return result;
}

// Returns a reader loan on every exit path.
class LoanGuard {
 public:
  LoanGuard(dds_entity_t reader, void** samples, int32_t count) noexcept
      : reader_(reader), samples_(samples), count_(count) {}
  ~LoanGuard() {
    if (count_ > 0) (void)dds_return_loan(reader_, samples_, count_);
  }
  LoanGuard(const LoanGuard&) = delete;
  LoanGuard& operator=(const LoanGuard&) = delete;

 private:
  dds_entity_t reader_;
  void** samples_;
  int32_t count_;
};

}  // namespace

ReaderBase::ReaderBase(const Subscriber& subscriber, const dds_topic_descriptor_t* descriptor,
                       std::string_view topic_name, const Qos& qos, ReaderCallbacks callbacks)
    : callbacks_(std::make_unique<ReaderCallbacks>(std::move(callbacks))),
      topic_(subscriber.participant(), descriptor, topic_name, nullptr) {
  const detail::ListenerPtr listener = detail::make_reader_listener(callbacks_.get());
  reader_ = Entity(check(dds_create_reader(subscriber.handle(), topic_.handle(), qos.native(), listener.get()),
                         "create reader for topic " + topic_.name() + " in partition \"" +
                             subscriber.partition() + "\""));
  data_condition_ = Entity(check(dds_create_readcondition(reader_.handle(), DDS_ANY_STATE),
                                 "create read condition for topic " + topic_.name()));
  waitset_ = Entity(check(dds_create_waitset(subscriber.participant()), "create waitset for topic " + topic_.name()));
  check(dds_waitset_attach(waitset_.handle(), data_condition_.handle(), 0), "attach reader " + topic_.name());
}

ReaderBase::~ReaderBase() {
  // Explicit order: the waitset and the condition before the reader, the reader before its callbacks.
  waitset_.reset();
  data_condition_.reset();
  reader_.reset();
}

ReaderBase::ReaderBase(ReaderBase&&) noexcept = default;

ReaderBase& ReaderBase::operator=(ReaderBase&& other) noexcept {
  if (this != &other) {
    waitset_ = std::move(other.waitset_);
    data_condition_ = std::move(other.data_condition_);
    reader_ = std::move(other.reader_);  // deletes our reader before its callbacks go
    topic_ = std::move(other.topic_);
    callbacks_ = std::move(other.callbacks_);
  }
  return *this;
}

bool ReaderBase::wait_for_data(std::chrono::nanoseconds timeout) const noexcept {
  const dds_duration_t relative = timeout == kInfinite ? DDS_INFINITY : static_cast<dds_duration_t>(timeout.count());
  return dds_waitset_wait(waitset_.handle(), nullptr, 0, relative) > 0;
}

std::uint32_t ReaderBase::matched_writers() const noexcept {
  dds_subscription_matched_status_t status{};
  if (dds_get_subscription_matched_status(reader_.handle(), &status) != DDS_RETCODE_OK) return 0;
  return status.current_count;
}

bool ReaderBase::wait_for_writers(std::uint32_t count, std::chrono::nanoseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (matched_writers() < count) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

DeadlineMissedStatus ReaderBase::deadline_missed_status() const noexcept {
  dds_requested_deadline_missed_status_t status{};
  if (dds_get_requested_deadline_missed_status(reader_.handle(), &status) != DDS_RETCODE_OK) return {};
  return {status.total_count, status.total_count_change, status.last_instance_handle};
}

LivelinessChangedStatus ReaderBase::liveliness_changed_status() const noexcept {
  dds_liveliness_changed_status_t status{};
  if (dds_get_liveliness_changed_status(reader_.handle(), &status) != DDS_RETCODE_OK) return {};
  return {status.alive_count, status.not_alive_count, status.alive_count_change, status.not_alive_count_change,
          status.last_publication_handle};
}

Qos ReaderBase::qos() const {
  Qos result;
  check(dds_get_qos(reader_.handle(), result.native()), "get QoS of reader " + topic_.name());
  return result;
}

TakeResult ReaderBase::read_unread_copy(void* out, std::size_t sample_size, std::size_t capacity) noexcept {
  auto* destination = static_cast<std::byte*>(out);
  const std::size_t room = std::min(kTakeBatch, capacity);
  if (room == 0) return {TakeStatus::no_data, 0};
  std::array<void*, kTakeBatch> loans{};  // loans[0] == nullptr: Cyclone lends its buffer
  std::array<dds_sample_info_t, kTakeBatch> sample_infos{};
  const int32_t read = dds_read_mask(reader_.handle(), loans.data(), sample_infos.data(), room,
                                     static_cast<uint32_t>(room), DDS_NOT_READ_SAMPLE_STATE);
  if (read < 0) return {TakeStatus::error, 0};
  const LoanGuard loan(reader_.handle(), loans.data(), read);
  std::size_t copied = 0;
  for (std::size_t i = 0; i < static_cast<std::size_t>(read); ++i) {
    if (!sample_infos[i].valid_data) continue;
    std::memcpy(destination + copied * sample_size, loans[i], sample_size);
    ++copied;
  }
  return {copied > 0 ? TakeStatus::ok : TakeStatus::no_data, copied};
}

TakeResult ReaderBase::take_copy(void* out, std::size_t sample_size, std::size_t capacity, SampleInfo* infos,
                                 std::size_t info_capacity, bool latest_only) noexcept {
  auto* destination = static_cast<std::byte*>(out);
  std::size_t copied = 0;
  for (;;) {
    const std::size_t room = latest_only ? kTakeBatch : std::min(kTakeBatch, capacity - copied);
    if (room == 0) break;
    std::array<void*, kTakeBatch> loans{};  // loans[0] == nullptr: Cyclone lends its buffer
    std::array<dds_sample_info_t, kTakeBatch> sample_infos{};
    const int32_t taken = dds_take(reader_.handle(), loans.data(), sample_infos.data(), room,
                                   static_cast<uint32_t>(room));
    if (taken < 0) return {TakeStatus::error, copied};
    const LoanGuard loan(reader_.handle(), loans.data(), taken);
    if (latest_only) {
      for (int32_t i = taken - 1; i >= 0; --i) {
        if (!sample_infos[static_cast<std::size_t>(i)].valid_data) continue;
        std::memcpy(destination, loans[static_cast<std::size_t>(i)], sample_size);
        if (info_capacity > 0) infos[0] = to_sample_info(sample_infos[static_cast<std::size_t>(i)]);
        copied = 1;
        break;
      }
    } else {
      for (std::size_t i = 0; i < static_cast<std::size_t>(taken); ++i) {
        if (!sample_infos[i].valid_data) continue;
        std::memcpy(destination + copied * sample_size, loans[i], sample_size);
        if (copied < info_capacity) infos[copied] = to_sample_info(sample_infos[i]);
        ++copied;
      }
    }
    if (static_cast<std::size_t>(taken) < room) break;
  }
  return {copied > 0 ? TakeStatus::ok : TakeStatus::no_data, copied};
}

TakeResult ReaderBase::take_into(void** samples, SampleInfo* infos, std::size_t count) noexcept {
  std::array<dds_sample_info_t, kTakeBatch> sample_infos{};
  const std::size_t want = std::min(count, kTakeBatch);
  const int32_t taken = dds_take(reader_.handle(), samples, sample_infos.data(), want, static_cast<uint32_t>(want));
  if (taken < 0) return {TakeStatus::error, 0};
  for (std::size_t i = 0; i < static_cast<std::size_t>(taken); ++i) infos[i] = to_sample_info(sample_infos[i]);
  return {taken > 0 ? TakeStatus::ok : TakeStatus::no_data, static_cast<std::size_t>(taken)};
}

}  // namespace cdpr::runtime::dds
