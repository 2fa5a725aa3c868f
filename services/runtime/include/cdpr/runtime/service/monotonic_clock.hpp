#pragma once
// CLOCK_MONOTONIC in nanoseconds, and absolute sleeps on it. Wall-clock time never shapes motion
// (docs/design/architecture.md "One clock"); these are for pacing and measuring compute time.

#include <cstdint>

namespace cdpr::runtime {

// [ns] CLOCK_MONOTONIC now.
[[nodiscard]] std::int64_t monotonic_now_ns() noexcept;

// Sleeps until CLOCK_MONOTONIC reaches `deadline_ns` (absolute; returns at once if it has).
// Retries on EINTR, so a signal does not shorten the sleep.
void sleep_until_ns(std::int64_t deadline_ns) noexcept;

}  // namespace cdpr::runtime
