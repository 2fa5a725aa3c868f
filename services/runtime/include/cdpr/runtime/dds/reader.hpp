#pragma once
// Reader<T>: typed DDS data reader. The caller always owns the storage:
//
//  - heap-free types (TopicTraits<T>::heap_free): take_latest(T&) / take_all(span<T>) take the
//    samples as a loan, copy the valid ones out (memcpy) and return the loan before returning.
//    No allocation in this layer; Cyclone reuses the reader's loan buffer every call.
//  - every type: take_latest(OwnedSample<T>&) / take_all(span<OwnedSample<T>>) deserialize into the
//    caller's samples, whose strings and sequences are reused and freed by OwnedSample.
//
// "latest" is the last valid sample in reader order; on keyed topics with several instances use
// take_all. Invalid samples (dispose / unregister notifications) are consumed but not returned.
// Take operations are noexcept and report DDS errors in TakeResult::status.

#include <algorithm>
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

#include "cdpr/runtime/dds/entity.hpp"
#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/runtime/dds/qos.hpp"
#include "cdpr/runtime/dds/reader_callbacks.hpp"
#include "cdpr/runtime/dds/sample_info.hpp"
#include "cdpr/runtime/dds/status.hpp"
#include "cdpr/runtime/dds/topic.hpp"

namespace cdpr::runtime::dds {

class Subscriber;

enum class TakeStatus : std::uint8_t { ok, no_data, error };

struct TakeResult {
  TakeStatus status{TakeStatus::no_data};
  std::size_t count{0};  // valid samples written to the caller's storage
};

// Untyped part, implemented in reader.cpp.
class ReaderBase {
 public:
  // Samples taken per DDS call by the take loops (bounded stack buffers).
  static constexpr std::size_t kTakeBatch = 32;

  ReaderBase(const Subscriber& subscriber, const dds_topic_descriptor_t* descriptor,
             std::string_view topic_name, const Qos& qos, ReaderCallbacks callbacks);
  ~ReaderBase();
  ReaderBase(ReaderBase&&) noexcept;
  ReaderBase& operator=(ReaderBase&&) noexcept;

  [[nodiscard]] EntityHandle handle() const noexcept { return reader_.handle(); }
  // Read condition triggered while the reader holds samples (attach it to a WaitSet).
  [[nodiscard]] EntityHandle data_condition() const noexcept { return data_condition_.handle(); }
  [[nodiscard]] const std::string& topic_name() const noexcept { return topic_.name(); }

  // Blocks until a sample is available or `timeout` elapsed. True if data is available.
  [[nodiscard]] bool wait_for_data(std::chrono::nanoseconds timeout) const noexcept;
  // Number of writers matched now.
  [[nodiscard]] std::uint32_t matched_writers() const noexcept;
  [[nodiscard]] bool wait_for_writers(std::uint32_t count, std::chrono::nanoseconds timeout) const;
  // Status getters (counts are cumulative; polling resets the *_change fields).
  [[nodiscard]] DeadlineMissedStatus deadline_missed_status() const noexcept;
  [[nodiscard]] LivelinessChangedStatus liveliness_changed_status() const noexcept;
  [[nodiscard]] Qos qos() const;

 protected:
  // Loaned take, copying up to `capacity` valid samples of `sample_size` bytes into `out`
  // (latest_only: keep only the last valid one, in out[0]).
  [[nodiscard]] TakeResult take_copy(void* out, std::size_t sample_size, std::size_t capacity,
                                     SampleInfo* infos, std::size_t info_capacity,
                                     bool latest_only) noexcept;
  // Loaned read of up to `capacity` valid samples not read before (they stay in the reader for a
  // later take, marked read).
  [[nodiscard]] TakeResult read_unread_copy(void* out, std::size_t sample_size, std::size_t capacity) noexcept;
  // Take into caller samples (not a loan), valid or not; infos[i] tells. count = samples taken.
  [[nodiscard]] TakeResult take_into(void** samples, SampleInfo* infos, std::size_t count) noexcept;

 private:
  std::unique_ptr<ReaderCallbacks> callbacks_;  // outlives reader_
  TopicBase topic_;
  Entity reader_;
  Entity data_condition_;
  Entity waitset_;  // private waitset of wait_for_data
};

template <TopicType T>
class Reader : public ReaderBase {
 public:
  Reader(const Subscriber& subscriber, const Qos& qos, ReaderCallbacks callbacks = {},
         std::string_view topic_name = TopicTraits<T>::default_name)
      : ReaderBase(subscriber, TopicTraits<T>::descriptor(), topic_name, qos, std::move(callbacks)) {}

  // Heap-free types: the newest valid sample into `out` (untouched when none).
  [[nodiscard]] TakeResult take_latest(T& out, SampleInfo* info = nullptr) noexcept
    requires HeapFreeTopicType<T>
  {
    return take_copy(&out, sizeof(T), 1, info, info != nullptr ? 1 : 0, true);
  }

  // Heap-free types: copies of up to out.size() samples not read before, oldest first, without
  // taking them (a listener can look at what arrived while the owner's take still gets every sample).
  [[nodiscard]] TakeResult read_unread(std::span<T> out) noexcept
    requires HeapFreeTopicType<T>
  {
    return read_unread_copy(out.data(), sizeof(T), out.size());
  }

  // Heap-free types: up to out.size() valid samples, oldest first; infos (optional) in parallel.
  [[nodiscard]] TakeResult take_all(std::span<T> out, std::span<SampleInfo> infos = {}) noexcept
    requires HeapFreeTopicType<T>
  {
    return take_copy(out.data(), sizeof(T), out.size(), infos.data(), infos.size(), false);
  }

  // Any type: the newest valid sample into `out` (untouched when none).
  [[nodiscard]] TakeResult take_latest(OwnedSample<T>& out, SampleInfo* info = nullptr) noexcept {
    TakeResult result{TakeStatus::no_data, 0};
    for (;;) {
      void* buffer = scratch_.get();
      SampleInfo scratch_info;
      const TakeResult one = take_into(&buffer, &scratch_info, 1);
      if (one.status == TakeStatus::error) return {TakeStatus::error, result.count};
      if (one.count == 0) return result;
      if (scratch_info.valid) {
        out.swap(scratch_);  // the previous `out` becomes scratch, its buffers get reused
        if (info != nullptr) *info = scratch_info;
        result = {TakeStatus::ok, 1};
      }
    }
  }

  // Any type: up to out.size() valid samples, oldest first; infos (optional) in parallel.
  [[nodiscard]] TakeResult take_all(std::span<OwnedSample<T>> out,
                                    std::span<SampleInfo> infos = {}) noexcept {
    std::size_t taken = 0;
    while (taken < out.size()) {
      const std::size_t want = std::min(kTakeBatch, out.size() - taken);
      std::array<void*, kTakeBatch> buffers{};
      std::array<SampleInfo, kTakeBatch> batch_infos{};
      for (std::size_t i = 0; i < want; ++i) buffers[i] = out[taken + i].get();
      const TakeResult batch = take_into(buffers.data(), batch_infos.data(), want);
      if (batch.status == TakeStatus::error) return {TakeStatus::error, taken};
      std::size_t kept = 0;
      for (std::size_t i = 0; i < batch.count; ++i) {
        if (!batch_infos[i].valid) continue;
        if (i != kept) out[taken + kept].swap(out[taken + i]);
        if (taken + kept < infos.size()) infos[taken + kept] = batch_infos[i];
        ++kept;
      }
      taken += kept;
      if (batch.count < want) break;
    }
    return {taken > 0 ? TakeStatus::ok : TakeStatus::no_data, taken};
  }

 private:
  OwnedSample<T> scratch_;  // receives samples until one is known valid
};

}  // namespace cdpr::runtime::dds
