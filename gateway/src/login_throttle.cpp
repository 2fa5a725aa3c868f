#include "cdpr/gateway/login_throttle.hpp"

#include <cmath>

namespace cdpr::gateway {

LoginThrottle::LoginThrottle(LoginLimits limits) : limits_(limits) {}

bool LoginThrottle::allowed(const std::string& address, Clock::time_point now) {
  const std::lock_guard lock(mutex_);
  const auto it = buckets_.find(address);
  return it == buckets_.end() || it->second.available(now) >= 1.0;
}

void LoginThrottle::record_failure(const std::string& address, Clock::time_point now) {
  const std::lock_guard lock(mutex_);
  auto it = buckets_.find(address);
  if (it == buckets_.end()) {
    if (buckets_.size() >= limits_.max_addresses) {
      // Forget the addresses that have recovered (full buckets) first; if none has, the whole map.
      for (auto entry = buckets_.begin(); entry != buckets_.end();) {
        entry = entry->second.available(now) >= limits_.burst ? buckets_.erase(entry) : std::next(entry);
      }
      if (buckets_.size() >= limits_.max_addresses) {
        buckets_.clear();
      }
    }
    it = buckets_.emplace(address, TokenBucket(limits_.burst, limits_.rate, now)).first;
  }
  (void)it->second.try_consume(1.0, now);
}

double LoginThrottle::retry_after_s(const std::string& address, Clock::time_point now) {
  const std::lock_guard lock(mutex_);
  const auto it = buckets_.find(address);
  if (it == buckets_.end()) {
    return 0.0;
  }
  const double missing = 1.0 - it->second.available(now); // [1]
  return missing <= 0.0 ? 0.0 : std::ceil(missing / limits_.rate);
}

} // namespace cdpr::gateway
