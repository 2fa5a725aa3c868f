// stop_from: the reference cdpr-control follows while PlatformSetpoint is stale. Checked against
// finite differences of its own pose (twist = d pose / dt, acceleration = d twist / dt), the
// constant-deceleration closed form (stop distance v^2 / 2a) and continuity at the start.

#include <gtest/gtest.h>

#include <cmath>

#include "cdpr/control/stale_setpoint.hpp"
#include "cdpr/model/pose.hpp"

namespace cdpr {
namespace {

Pose start_pose() {
  Pose p;
  p.position = Vec3(0.4, -0.2, 1.1);
  p.rotation = rotation_exp(Vec3(0.02, -0.01, 0.05));
  return p;
}

TEST(StaleSetpoint, StartsAtTheLastReferenceWithItsTwist) {
  Twist v;
  v << 0.1, 0.0, -0.05, 0.0, 0.0, 0.02;
  const auto r = stop_from(start_pose(), v, 0.0, 2.0);
  EXPECT_LT((r.pose.position - start_pose().position).norm(), 1e-15);
  EXPECT_LT((r.pose.rotation - start_pose().rotation).norm(), 1e-15);
  EXPECT_LT((r.twist - v).norm(), 1e-15);
  EXPECT_FALSE(r.at_rest);
}

TEST(StaleSetpoint, StopsAtTheDecelerationAfterVSquaredOverTwoA) {
  Twist v;
  v << 0.0, 0.1, 0.0, 0.0, 0.0, 0.0;  // 0.1 m/s along y (ROWC raster speed)
  const double a = 2.0;                // [m/s^2] ROWC stop deceleration
  const double t_s = 0.1 / a;
  const auto mid = stop_from(start_pose(), v, 0.5 * t_s, a);
  EXPECT_NEAR(mid.twist(1), 0.05, 1e-12) << "[m/s] linear decay";
  EXPECT_NEAR(mid.acceleration(1), -a, 1e-12) << "[m/s^2]";
  const auto end = stop_from(start_pose(), v, t_s, a);
  EXPECT_TRUE(end.at_rest);
  EXPECT_NEAR(end.pose.position.y() - start_pose().position.y(), 0.1 * 0.1 / (2 * a), 1e-12) << "[m] v^2 / 2a";
  EXPECT_EQ(end.twist.norm(), 0.0);
  EXPECT_EQ(end.acceleration.norm(), 0.0);
  const auto later = stop_from(start_pose(), v, 5.0, a);
  EXPECT_LT((later.pose.position - end.pose.position).norm(), 1e-15) << "holds where it stopped";
}

TEST(StaleSetpoint, TwistAndAccelerationAreTheDerivativesOfThePose) {
  Twist v;
  v << 0.12, -0.04, 0.03, 0.05, -0.02, 0.08;  // [m/s, rad/s]
  const double a = 2.0;
  const double h = 1e-6;
  for (const double t : {0.002, 0.01, 0.03, 0.055}) {
    const auto r = stop_from(start_pose(), v, t, a);
    const auto plus = stop_from(start_pose(), v, t + h, a);
    const auto minus = stop_from(start_pose(), v, t - h, a);
    const Vec3 linear = (plus.pose.position - minus.pose.position) / (2 * h);
    const Vec3 angular = rotation_log(plus.pose.rotation * minus.pose.rotation.transpose()) / (2 * h);
    EXPECT_LT((linear - r.twist.head<3>()).norm(), 1e-7) << "t = " << t;
    EXPECT_LT((angular - r.twist.tail<3>()).norm(), 1e-7) << "t = " << t;
    EXPECT_LT(((plus.twist - minus.twist) / (2 * h) - r.acceleration).norm(), 1e-6) << "t = " << t;
  }
}

TEST(StaleSetpoint, AnAngularTwistStopsOverItsTravelAtOneMetre) {
  Twist v = Twist::Zero();
  v(5) = 0.2;  // [rad/s] about z only
  const double a = 10.0;
  const auto end = stop_from(start_pose(), v, 1.0, a);
  EXPECT_TRUE(end.at_rest);
  const double turned = rotation_log(end.pose.rotation * start_pose().rotation.transpose()).z();
  EXPECT_NEAR(turned, 0.2 * 0.2 / (2 * a), 1e-12) << "[rad] as 0.2 m/s stopping at 10 m/s^2";
}

TEST(StaleSetpoint, AtRestOrWithoutADecelerationTheReferenceHolds) {
  const auto still = stop_from(start_pose(), Twist::Zero(), 0.5, 2.0);
  EXPECT_TRUE(still.at_rest);
  EXPECT_LT((still.pose.position - start_pose().position).norm(), 1e-15);
  Twist v = Twist::Zero();
  v(0) = 0.1;
  const auto no_limit = stop_from(start_pose(), v, 0.5, 0.0);
  EXPECT_TRUE(no_limit.at_rest);
  EXPECT_LT((no_limit.pose.position - start_pose().position).norm(), 1e-15);
}

}  // namespace
}  // namespace cdpr
