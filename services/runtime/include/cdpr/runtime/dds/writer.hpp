#pragma once
// Writer<T>: typed DDS data writer. write() is the hot path: noexcept, no allocation in this layer
// (Cyclone DDS serializes into its own pooled buffers), result as [[nodiscard]] WriteResult.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string_view>

#include "cdpr/runtime/dds/entity.hpp"
#include "cdpr/runtime/dds/qos.hpp"
#include "cdpr/runtime/dds/status.hpp"
#include "cdpr/runtime/dds/topic.hpp"
#include "cdpr/runtime/dds/writer_callbacks.hpp"

namespace cdpr::runtime::dds {

class Publisher;

enum class WriteResult : std::uint8_t {
  ok,
  timeout,  // reliable writer blocked longer than max_blocking_time (resources full)
  error,    // any other DDS error (entity deleted, bad sample...)
};

// Untyped part, implemented in writer.cpp.
class WriterBase {
 public:
  WriterBase(const Publisher& publisher, const dds_topic_descriptor_t* descriptor,
             std::string_view topic_name, const Qos& qos, WriterCallbacks callbacks);
  ~WriterBase();
  WriterBase(WriterBase&&) noexcept;
  WriterBase& operator=(WriterBase&&) noexcept;

  [[nodiscard]] EntityHandle handle() const noexcept { return writer_.handle(); }
  [[nodiscard]] const std::string& topic_name() const noexcept { return topic_.name(); }
  // Number of readers matched now.
  [[nodiscard]] std::uint32_t matched_readers() const noexcept;
  // Waits (polling every millisecond) until at least `count` readers are matched.
  [[nodiscard]] bool wait_for_readers(std::uint32_t count, std::chrono::nanoseconds timeout) const;
  [[nodiscard]] DeadlineMissedStatus deadline_missed_status() const noexcept;
  // Blocks until every matched reliable reader acknowledged what was written, at most `timeout`.
  [[nodiscard]] bool wait_for_acknowledgments(std::chrono::nanoseconds timeout) const noexcept;
  // Asserts liveliness (only meaningful with manual liveliness kinds).
  [[nodiscard]] bool assert_liveliness() noexcept;
  // The QoS the writer was created with.
  [[nodiscard]] Qos qos() const;

 protected:
  [[nodiscard]] WriteResult write_untyped(const void* sample) noexcept;
  [[nodiscard]] WriteResult write_untyped(const void* sample, std::int64_t source_timestamp_ns) noexcept;
  [[nodiscard]] WriteResult dispose_untyped(const void* key_sample) noexcept;
  [[nodiscard]] WriteResult unregister_untyped(const void* key_sample) noexcept;

 private:
  std::unique_ptr<WriterCallbacks> callbacks_;  // stable address for the listener; outlives writer_
  TopicBase topic_;
  Entity writer_;
};

template <TopicType T>
class Writer : public WriterBase {
 public:
  Writer(const Publisher& publisher, const Qos& qos, WriterCallbacks callbacks = {},
         std::string_view topic_name = TopicTraits<T>::default_name)
      : WriterBase(publisher, TopicTraits<T>::descriptor(), topic_name, qos, std::move(callbacks)) {}

  [[nodiscard]] WriteResult write(const T& sample) noexcept { return write_untyped(&sample); }
  // With an explicit source time stamp [ns] (DDS time base: ns since the UNIX epoch).
  [[nodiscard]] WriteResult write(const T& sample, std::int64_t source_timestamp_ns) noexcept {
    return write_untyped(&sample, source_timestamp_ns);
  }
  // Keyed topics: dispose / unregister the instance whose key fields are those of `key`.
  [[nodiscard]] WriteResult dispose(const T& key) noexcept { return dispose_untyped(&key); }
  [[nodiscard]] WriteResult unregister(const T& key) noexcept { return unregister_untyped(&key); }
};

}  // namespace cdpr::runtime::dds
