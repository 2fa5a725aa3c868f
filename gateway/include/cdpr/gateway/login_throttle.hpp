#pragma once

#include <chrono>
#include <map>
#include <mutex>
#include <string>

#include "cdpr/gateway/gateway_options.hpp"
#include "cdpr/gateway/token_bucket.hpp"

namespace cdpr::gateway {

// Failed logins per client address (IP, without the port). Each address has a bucket of
// `limits.burst` failures refilled at `limits.rate`; while it holds less than one failure, every
// login attempt from that address is refused (HTTP 429) before its token is even looked at, so
// guessing is slowed to `rate` per second and other addresses are not affected. Thread-safe.
class LoginThrottle {
public:
  using Clock = TokenBucket::Clock;

  explicit LoginThrottle(LoginLimits limits);

  // False while `address` has used up its failures (the attempt is refused).
  [[nodiscard]] bool allowed(const std::string& address, Clock::time_point now);
  // One failed login from `address`.
  void record_failure(const std::string& address, Clock::time_point now);
  // [s] until `address` may try again (0 when allowed).
  [[nodiscard]] double retry_after_s(const std::string& address, Clock::time_point now);

private:
  const LoginLimits limits_;
  std::mutex mutex_;
  std::map<std::string, TokenBucket> buckets_;
};

} // namespace cdpr::gateway
