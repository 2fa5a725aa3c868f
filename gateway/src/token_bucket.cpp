#include "cdpr/gateway/token_bucket.hpp"

#include <algorithm>

namespace cdpr::gateway {

TokenBucket::TokenBucket(double capacity, double refill_rate, Clock::time_point now)
    : capacity_(capacity), refill_rate_(refill_rate), tokens_(capacity), last_refill_(now) {}

void TokenBucket::refill(Clock::time_point now) {
  if (now <= last_refill_) {
    return;
  }
  const double elapsed = std::chrono::duration<double>(now - last_refill_).count(); // [s]
  tokens_ = std::min(capacity_, tokens_ + elapsed * refill_rate_);
  last_refill_ = now;
}

bool TokenBucket::try_consume(double amount, Clock::time_point now) {
  refill(now);
  if (amount > tokens_) {
    return false;
  }
  tokens_ -= amount;
  return true;
}

double TokenBucket::available(Clock::time_point now) {
  refill(now);
  return tokens_;
}

} // namespace cdpr::gateway
