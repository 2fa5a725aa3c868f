#pragma once
// PeriodicTimer: paces a loop at a fixed period with absolute sleeps on CLOCK_MONOTONIC, so the
// period does not drift with the loop's compute time.
//
//   PeriodicTimer timer(std::chrono::milliseconds(2));   // 500 Hz
//   while (!host.stop_requested()) { const auto tick = timer.wait_next(); ... }
//
// When the loop is late by whole periods they are skipped (counted, not replayed in a burst).

#include <chrono>
#include <cstdint>

namespace cdpr::runtime {

struct Tick {
  std::uint64_t index{0};        // period number since start (skipped periods included)
  std::int64_t scheduled_ns{0};  // [ns] CLOCK_MONOTONIC time this period was due
  std::int64_t lateness_ns{0};   // [ns] how late wait_next() returned (>= 0)
  std::uint64_t skipped{0};      // periods skipped because the loop overran them
};

class PeriodicTimer {
 public:
  // The first period is due at start_ns + period. Throws std::invalid_argument if period <= 0.
  explicit PeriodicTimer(std::chrono::nanoseconds period);
  PeriodicTimer(std::chrono::nanoseconds period, std::int64_t start_ns);

  // Sleeps until the next due time and returns it. noexcept, allocation-free.
  [[nodiscard]] Tick wait_next() noexcept;

  [[nodiscard]] std::chrono::nanoseconds period() const noexcept { return std::chrono::nanoseconds(period_ns_); }
  [[nodiscard]] std::int64_t next_due_ns() const noexcept { return next_due_ns_; }
  // Periods skipped since start.
  [[nodiscard]] std::uint64_t overruns() const noexcept { return overruns_; }

 private:
  std::int64_t period_ns_;
  std::int64_t next_due_ns_;
  std::uint64_t index_{0};
  std::uint64_t overruns_{0};
};

}  // namespace cdpr::runtime
