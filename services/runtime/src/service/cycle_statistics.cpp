#include "cdpr/runtime/service/cycle_statistics.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

namespace cdpr::runtime {

std::size_t CycleStatistics::bin_of(std::uint64_t value_ns) noexcept {
  if (value_ns < kSubBins) return static_cast<std::size_t>(value_ns);
  const auto msb = static_cast<std::size_t>(std::bit_width(value_ns)) - 1;  // >= kSubBinBits
  const std::size_t shift = msb - kSubBinBits;
  const auto sub = static_cast<std::size_t>((value_ns >> shift) - kSubBins);  // 0..kSubBins-1
  return std::min(kSubBins + shift * kSubBins + sub, kBinCount - 1);
}

std::uint64_t CycleStatistics::bin_upper_edge(std::size_t bin) noexcept {
  if (bin < kSubBins) return bin;
  const std::size_t shift = (bin - kSubBins) / kSubBins;
  const std::size_t sub = (bin - kSubBins) % kSubBins;
  if (shift + kSubBinBits + 1 >= 64) return std::numeric_limits<std::uint64_t>::max();
  return ((static_cast<std::uint64_t>(kSubBins + sub + 1)) << shift) - 1;
}

void CycleStatistics::record(std::chrono::nanoseconds compute_time, bool deadline_missed) noexcept {
  const std::int64_t value = std::max<std::int64_t>(compute_time.count(), 0);
  bins_[bin_of(static_cast<std::uint64_t>(value))].fetch_add(1, std::memory_order_relaxed);
  cycles_.fetch_add(1, std::memory_order_relaxed);
  if (deadline_missed) missed_.fetch_add(1, std::memory_order_relaxed);
  std::int64_t previous = max_ns_.load(std::memory_order_relaxed);
  while (value > previous && !max_ns_.compare_exchange_weak(previous, value, std::memory_order_relaxed)) {
  }
}

std::int64_t CycleStatistics::percentile_ns(double fraction) const noexcept {
  std::uint64_t total = 0;
  for (const auto& bin : bins_) total += bin.load(std::memory_order_relaxed);
  if (total == 0) return 0;
  const double clamped = std::clamp(fraction, 0.0, 1.0);
  const auto rank = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::ceil(clamped * static_cast<double>(total))));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < kBinCount; ++i) {
    seen += bins_[i].load(std::memory_order_relaxed);
    if (seen >= rank) {
      const std::uint64_t edge = bin_upper_edge(i);
      const auto max = static_cast<std::uint64_t>(max_ns_.load(std::memory_order_relaxed));
      return static_cast<std::int64_t>(std::min(edge, std::max<std::uint64_t>(max, 0)));
    }
  }
  return max_ns_.load(std::memory_order_relaxed);
}

CycleStatisticsSnapshot CycleStatistics::snapshot() const noexcept {
  CycleStatisticsSnapshot result;
  result.cycles = cycles_.load(std::memory_order_relaxed);
  result.missed_deadlines = missed_.load(std::memory_order_relaxed);
  result.p50_ns = percentile_ns(0.50);
  result.p99_ns = percentile_ns(0.99);
  result.max_ns = max_ns_.load(std::memory_order_relaxed);
  return result;
}

void CycleStatistics::reset() noexcept {
  for (auto& bin : bins_) bin.store(0, std::memory_order_relaxed);
  cycles_.store(0, std::memory_order_relaxed);
  missed_.store(0, std::memory_order_relaxed);
  max_ns_.store(0, std::memory_order_relaxed);
}

}  // namespace cdpr::runtime
