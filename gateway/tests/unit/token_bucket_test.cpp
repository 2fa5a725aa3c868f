#include "cdpr/gateway/token_bucket.hpp"

#include <gtest/gtest.h>

namespace cdpr::gateway {
namespace {

using namespace std::chrono_literals;

TEST(TokenBucket, AllowsTheBurstThenRefillsAtTheRate) {
  const auto t0 = TokenBucket::Clock::time_point{} + 1h;
  TokenBucket bucket(10.0, 100.0, t0);
  for (int i = 0; i < 10; ++i) {
    EXPECT_TRUE(bucket.try_consume(1.0, t0));
  }
  EXPECT_FALSE(bucket.try_consume(1.0, t0));
  EXPECT_TRUE(bucket.try_consume(1.0, t0 + 10ms)); // 100/s * 10 ms = 1 token
  EXPECT_FALSE(bucket.try_consume(1.0, t0 + 10ms));
  EXPECT_DOUBLE_EQ(bucket.available(t0 + 10s), 10.0); // capped at the capacity
}

TEST(TokenBucket, RefusedRequestTakesNothing) {
  const auto t0 = TokenBucket::Clock::time_point{} + 1h;
  TokenBucket bucket(5.0, 1.0, t0);
  EXPECT_FALSE(bucket.try_consume(6.0, t0));
  EXPECT_DOUBLE_EQ(bucket.available(t0), 5.0);
}

} // namespace
} // namespace cdpr::gateway
