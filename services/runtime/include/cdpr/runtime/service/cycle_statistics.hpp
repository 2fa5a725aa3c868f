#pragma once
// CycleStatistics: counts cycles and deadline misses and keeps a histogram of compute times for
// percentiles. record() is allocation-free, lock-free and wait-free for a single recording
// thread; snapshot() may run concurrently on another thread (the ServiceStatus publisher) and
// sees a slightly stale but consistent-enough view.
//
// Histogram: log-linear bins, 16 per power of two (values below 16 ns exact), so a percentile is
// reported as the upper edge of its bin: at most 1/16 (6.25 %) above the true value.

#include <array>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>

namespace cdpr::runtime {

struct CycleStatisticsSnapshot {
  std::uint64_t cycles{0};
  std::uint64_t missed_deadlines{0};
  std::int64_t p50_ns{0};  // [ns] compute-time median (bin upper edge)
  std::int64_t p99_ns{0};  // [ns] compute-time 99th percentile (bin upper edge)
  std::int64_t max_ns{0};  // [ns] exact maximum
};

class CycleStatistics {
 public:
  static constexpr std::size_t kSubBinBits = 4;
  static constexpr std::size_t kSubBins = std::size_t{1} << kSubBinBits;
  static constexpr std::size_t kBinCount = kSubBins + (63 - kSubBinBits) * kSubBins;

  // One cycle with `compute_time`; `deadline_missed` when it did not finish within its period.
  void record(std::chrono::nanoseconds compute_time, bool deadline_missed) noexcept;
  // Same with the miss decided against `period`.
  void record_against(std::chrono::nanoseconds compute_time, std::chrono::nanoseconds period) noexcept {
    record(compute_time, compute_time > period);
  }

  [[nodiscard]] CycleStatisticsSnapshot snapshot() const noexcept;
  // [ns] upper edge of the bin holding the `fraction` quantile (0..1); 0 when nothing recorded.
  [[nodiscard]] std::int64_t percentile_ns(double fraction) const noexcept;
  void reset() noexcept;

  // Bin of a value and the largest value of a bin (exposed for tests).
  [[nodiscard]] static std::size_t bin_of(std::uint64_t value_ns) noexcept;
  [[nodiscard]] static std::uint64_t bin_upper_edge(std::size_t bin) noexcept;

 private:
  std::array<std::atomic<std::uint64_t>, kBinCount> bins_{};
  std::atomic<std::uint64_t> cycles_{0};
  std::atomic<std::uint64_t> missed_{0};
  std::atomic<std::int64_t> max_ns_{0};
};

}  // namespace cdpr::runtime
