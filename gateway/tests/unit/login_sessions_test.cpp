#include "cdpr/gateway/login_sessions.hpp"
#include "cdpr/gateway/login_throttle.hpp"

#include <gtest/gtest.h>

namespace cdpr::gateway {
namespace {

using namespace std::chrono_literals;

TEST(LoginSessions, ASessionGrantsItsIdentityUntilItExpires) {
  LoginSessions sessions(60s, 8);
  const auto t0 = LoginSessions::Clock::time_point{} + 1000s;
  const std::string id = sessions.create(Identity{Role::operator_, "olga", true}, "token-of-olga-123", t0);
  EXPECT_EQ(id.size(), 64U);
  ASSERT_TRUE(sessions.find(id, t0 + 59s));
  EXPECT_EQ(sessions.find(id, t0 + 59s)->name, "olga");
  EXPECT_FALSE(sessions.find(id, t0 + 60s));
  EXPECT_FALSE(sessions.find(id.substr(0, 63), t0));
  EXPECT_FALSE(sessions.find("", t0));
}

TEST(LoginSessions, TheExpiryOfASessionIsItsLoginPlusTheLifetimeHoweverOftenItIsUsed) {
  LoginSessions sessions(60s, 8);
  const auto t0 = LoginSessions::Clock::time_point{} + 1000s;
  const std::string id = sessions.create(Identity{Role::operator_, "olga", true}, "token-of-olga-123", t0);
  for (const auto later : {1s, 30s, 59s}) {
    ASSERT_TRUE(sessions.find(id, t0 + later));
    ASSERT_EQ(sessions.expiry(id, t0 + later), t0 + 60s) << later.count();
  }
  EXPECT_FALSE(sessions.expiry(id, t0 + 60s));
  EXPECT_FALSE(sessions.expiry("unknown", t0));
  ASSERT_TRUE(sessions.revoke(id));
  EXPECT_FALSE(sessions.expiry(id, t0 + 1s));
}

TEST(LoginSessions, IdsAreRandomAndDistinct) {
  LoginSessions sessions(60s, 8);
  const auto now = LoginSessions::Clock::now();
  EXPECT_NE(sessions.create(Identity{}, "a", now), sessions.create(Identity{}, "a", now));
}

TEST(LoginSessions, RevokedAndOverflowingSessionsEnd) {
  LoginSessions sessions(3600s, 2);
  const auto now = LoginSessions::Clock::now();
  const auto a = sessions.create(Identity{Role::viewer, "a", true}, "ta", now);
  const auto b = sessions.create(Identity{Role::viewer, "b", true}, "tb", now);
  EXPECT_TRUE(sessions.revoke(b));
  EXPECT_FALSE(sessions.revoke(b));
  EXPECT_FALSE(sessions.find(b, now));
  const auto c = sessions.create(Identity{Role::viewer, "c", true}, "tc", now);
  const auto d = sessions.create(Identity{Role::viewer, "d", true}, "td", now); // a, the oldest, goes
  EXPECT_FALSE(sessions.find(a, now));
  EXPECT_TRUE(sessions.find(c, now));
  EXPECT_TRUE(sessions.find(d, now));
  EXPECT_EQ(sessions.revoke_unless([](const std::string& token, const Identity&) { return token == "td"; }), 1U);
  EXPECT_FALSE(sessions.find(c, now));
  EXPECT_TRUE(sessions.find(d, now));
}

TEST(LoginThrottle, RefusesAnAddressAfterItsBurstOfFailuresUntilTheyRefill) {
  LoginThrottle throttle(LoginLimits{3.0, 0.5, 16});
  const auto t0 = LoginThrottle::Clock::time_point{} + 100s;
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(throttle.allowed("10.0.0.7", t0)) << i;
    throttle.record_failure("10.0.0.7", t0);
  }
  EXPECT_FALSE(throttle.allowed("10.0.0.7", t0));
  EXPECT_TRUE(throttle.allowed("10.0.0.8", t0)); // another address is not affected
  EXPECT_DOUBLE_EQ(throttle.retry_after_s("10.0.0.7", t0), 2.0);
  EXPECT_FALSE(throttle.allowed("10.0.0.7", t0 + 1900ms));
  EXPECT_TRUE(throttle.allowed("10.0.0.7", t0 + 2s)); // 0.5 failures per second forgiven
}

TEST(LoginThrottle, BoundsTheAddressesItTracks) {
  LoginThrottle throttle(LoginLimits{1.0, 0.001, 4});
  const auto now = LoginThrottle::Clock::now();
  for (int i = 0; i < 10; ++i) {
    throttle.record_failure("10.0.0." + std::to_string(i), now);
  }
  EXPECT_FALSE(throttle.allowed("10.0.0.9", now)); // the newest is tracked
}

TEST(ConstantTimeEqual, ComparesWholeStrings) {
  EXPECT_TRUE(constant_time_equal("abc", "abc"));
  EXPECT_FALSE(constant_time_equal("abc", "abd"));
  EXPECT_FALSE(constant_time_equal("abc", "abcd"));
  EXPECT_FALSE(constant_time_equal("", "a"));
}

} // namespace
} // namespace cdpr::gateway
