#include "cdpr/runtime/service/periodic_timer.hpp"

#include <stdexcept>
#include <string>

#include "cdpr/runtime/service/monotonic_clock.hpp"

namespace cdpr::runtime {

PeriodicTimer::PeriodicTimer(std::chrono::nanoseconds period) : PeriodicTimer(period, monotonic_now_ns()) {}

PeriodicTimer::PeriodicTimer(std::chrono::nanoseconds period, std::int64_t start_ns)
    : period_ns_(period.count()), next_due_ns_(start_ns + period.count()) {
  if (period_ns_ <= 0) {
    throw std::invalid_argument("timer period = " + std::to_string(period_ns_) + " ns: expected > 0");
  }
}

Tick PeriodicTimer::wait_next() noexcept {
  sleep_until_ns(next_due_ns_);
  const std::int64_t now = monotonic_now_ns();
  Tick tick;
  tick.lateness_ns = now - next_due_ns_;
  if (tick.lateness_ns >= period_ns_) {
    // Late by whole periods: jump to the most recent due time instead of replaying them.
    const auto skipped = static_cast<std::uint64_t>(tick.lateness_ns / period_ns_);
    next_due_ns_ += static_cast<std::int64_t>(skipped) * period_ns_;
    index_ += skipped;
    overruns_ += skipped;
    tick.skipped = skipped;
    tick.lateness_ns = now - next_due_ns_;
  }
  tick.index = index_;
  tick.scheduled_ns = next_due_ns_;
  ++index_;
  next_due_ns_ += period_ns_;
  return tick;
}

}  // namespace cdpr::runtime
