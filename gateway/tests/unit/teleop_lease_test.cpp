#include "cdpr/gateway/teleop_lease.hpp"

#include <gtest/gtest.h>

namespace cdpr::gateway {
namespace {

using namespace std::chrono_literals;
using Decision = TeleopLease::Decision;

const auto t0 = TeleopLease::Clock::time_point{} + 1h;

TEST(TeleopLease, FirstDeadManTakesItOthersAreRefused) {
  TeleopLease lease(250ms);
  EXPECT_EQ(lease.on_input(1, "olga", true, t0), Decision::acquired);
  EXPECT_EQ(lease.on_input(2, "otto", true, t0), Decision::refused);
  EXPECT_EQ(lease.on_input(1, "olga", true, t0 + 10ms), Decision::renewed);
  ASSERT_TRUE(lease.holder());
  EXPECT_EQ(lease.holder()->name, "olga");
}

TEST(TeleopLease, DeadManReleaseFreesIt) {
  TeleopLease lease(250ms);
  EXPECT_EQ(lease.on_input(1, "olga", false, t0), Decision::ignored);
  EXPECT_EQ(lease.on_input(1, "olga", true, t0), Decision::acquired);
  EXPECT_EQ(lease.on_input(2, "otto", false, t0), Decision::refused);
  EXPECT_EQ(lease.on_input(1, "olga", false, t0), Decision::released);
  EXPECT_FALSE(lease.holder());
  EXPECT_EQ(lease.on_input(2, "otto", true, t0), Decision::acquired);
}

TEST(TeleopLease, StaleInputExpiresItAfterTheTimeout) {
  TeleopLease lease(250ms);
  ASSERT_EQ(lease.on_input(1, "olga", true, t0), Decision::acquired);
  EXPECT_FALSE(lease.expire_stale(t0 + 250ms));
  const auto former = lease.expire_stale(t0 + 251ms);
  ASSERT_TRUE(former);
  EXPECT_EQ(former->session_id, 1U);
  EXPECT_FALSE(lease.holder());
}

TEST(TeleopLease, ReleaseOnlyByTheHolder) {
  TeleopLease lease(250ms);
  ASSERT_EQ(lease.on_input(1, "olga", true, t0), Decision::acquired);
  EXPECT_FALSE(lease.release(2));
  EXPECT_TRUE(lease.release(1));
  EXPECT_FALSE(lease.release(1));
}

} // namespace
} // namespace cdpr::gateway
