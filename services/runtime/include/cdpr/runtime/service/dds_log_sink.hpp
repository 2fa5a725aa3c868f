#pragma once
// DdsLogSink: a spdlog sink that publishes the service's log lines on the LogLine topic
// (idl/dds/log.idl), so that the gateway shows them on /log and the recorder records them, both
// as foxglove.Log (docs/foxglove.md "Log lines"). ServiceHost installs one on spdlog's default
// logger for every service; the console and the log file are unchanged.
//
// The caller of spdlog is never held up by DDS:
//   - log() copies the record into one slot of a ring allocated at construction (fixed-size
//     slots: the message is cut at LOG_MESSAGE_LENGTH, the file name at LOG_FILE_LENGTH) under a
//     mutex held only for that copy; no allocation, no system call, no DDS call;
//   - a publisher thread of the sink writes the queued lines (cdpr_LogLine, heap-free);
//   - lines over the rate limit (a token bucket of `rate` lines/s and `burst` lines, on the
//     records' own time stamps) or arriving while the ring is full are not published; the next
//     published line says how many were left out (LogLine.dropped_before).
// Lines below `level` (info by default; never below the logger's own --log-level, which spdlog
// applies first) are not published.
// The source location (file:line) is the one of the spdlog record: it is present only for calls
// through the SPDLOG_* macros (SPDLOG_INFO, SPDLOG_LOGGER_WARN, ...), empty for spdlog::info().
//
// Thread-safety: log() from any thread; stop() once, by the owner, before the publisher (and its
// participant) is deleted. After stop() the sink stays installed and drops every record.

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <spdlog/sinks/sink.h>

#include "cdpr/runtime/dds/publisher.hpp"
#include "cdpr/runtime/dds/writer.hpp"

namespace cdpr::runtime {

struct DdsLogSinkOptions {
  std::string name;                              // service name, LogLine.name (cut at 31 characters)
  spdlog::level::level_enum level{spdlog::level::info};  // lowest level published
  double rate{50.0};                             // [lines/s] sustained publishing rate, > 0
  double burst{200.0};                           // [lines] burst above the rate, >= 1
  std::size_t queue_slots{256};                  // lines waiting for the publisher thread, >= 1
  std::chrono::milliseconds flush_period{20};    // publisher thread wake-up without a new line
};

// Counters since construction, for tests and diagnostics.
struct DdsLogSinkCounters {
  std::uint64_t published{0};   // lines written on LogLine
  std::uint64_t dropped{0};     // lines left out (rate limit, full ring, failed write)
};

// "trace", "debug", "info", "warn", "error" or "critical" (the --log-level names).
[[nodiscard]] std::string_view log_level_name(cdpr_LogLevel level) noexcept;

class DdsLogSink final : public spdlog::sinks::sink {
 public:
  // Creates the LogLine writer on `publisher` and starts the publisher thread. Throws
  // std::invalid_argument naming the option for a rate, burst or queue out of range.
  DdsLogSink(const dds::Publisher& publisher, DdsLogSinkOptions options);
  ~DdsLogSink() override;
  DdsLogSink(const DdsLogSink&) = delete;
  DdsLogSink& operator=(const DdsLogSink&) = delete;

  void log(const spdlog::details::log_msg& message) override;
  void flush() override;
  void set_pattern(const std::string&) override {}
  void set_formatter(std::unique_ptr<spdlog::formatter>) override {}

  // Publishes what is queued (bounded wait), stops the thread and deletes the writer.
  void stop();

  [[nodiscard]] DdsLogSinkCounters counters() const;

 private:
  struct Slot;
  void publisher_loop();
  // Writes the queued lines; returns when the ring is empty.
  void publish_queued();

  DdsLogSinkOptions options_;
  std::optional<dds::Writer<cdpr_LogLine>> writer_;  // publisher thread only; reset by stop()
  cdpr_LogLine sample_{};                             // publisher thread only

  mutable std::mutex mutex_;  // guards everything below
  std::condition_variable wake_;
  std::vector<Slot> slots_;   // ring, allocated once
  std::size_t head_{0};       // next slot to publish
  std::size_t count_{0};      // queued slots
  double tokens_;             // [lines] token bucket
  std::int64_t bucket_stamp_ns_{0};  // [ns] record time of the last refill
  std::uint32_t dropped_since_published_{0};
  DdsLogSinkCounters counters_;
  bool stopping_{false};
  bool stopped_{false};
  std::thread thread_;
};

}  // namespace cdpr::runtime
