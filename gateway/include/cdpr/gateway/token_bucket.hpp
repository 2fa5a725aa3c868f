#pragma once

#include <chrono>

namespace cdpr::gateway {

// Classic token bucket: holds up to `capacity` tokens, refilled at `refill_rate` tokens per second.
// Not thread-safe; each client session owns its buckets.
class TokenBucket {
public:
  using Clock = std::chrono::steady_clock;

  // Starts full at `now`.
  TokenBucket(double capacity, double refill_rate, Clock::time_point now);

  // Takes `amount` tokens if that many are available at `now`; returns false (taking none) if not.
  [[nodiscard]] bool try_consume(double amount, Clock::time_point now);

  [[nodiscard]] double available(Clock::time_point now);

private:
  void refill(Clock::time_point now);

  double capacity_;
  double refill_rate_; // [1/s]
  double tokens_;
  Clock::time_point last_refill_;
};

} // namespace cdpr::gateway
