#include "cdpr/trajectory/stop_profile.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace cdpr {
namespace {

// Integrates the sampled velocity (trapezoid at 10 kHz): an independent check of the distance.
double integrated_distance(const StopProfile& p) {
  const double dt = 1e-4;
  double d = 0.0;
  for (double t = 0.0; t < p.total; t += dt) {
    d += 0.5 * (p.sample(t).v + p.sample(std::min(t + dt, p.total)).v) * std::min(dt, p.total - t);
  }
  return d;
}

TEST(StopProfile, FixedWindowFromPointFourMetresPerSecondTravelsOneHundredMillimetres) {
  StopProfile p;
  ASSERT_EQ(fixed_window_stop(0.4, 0.0, 0.5, p, 10.0, 10.0), StopStatus::kOk);
  EXPECT_NEAR(p.total, 0.5, 1e-12);
  EXPECT_NEAR(p.distance, 0.4 * 0.5 / 2.0, 1e-12);
  EXPECT_NEAR(integrated_distance(p), 0.1, 1e-6);
  EXPECT_NEAR(p.peak_deceleration, 2.0 * 0.4 / 0.5, 1e-12);
  EXPECT_NEAR(p.peak_jerk, 4.0 * 0.4 / 0.25, 1e-12);
  const SCurveState end = p.sample(0.5);
  EXPECT_EQ(end.v, 0.0);
  EXPECT_NEAR(p.sample(0.5 - 1e-9).v, 0.0, 1e-8);
  EXPECT_NEAR(p.sample(0.5 - 1e-9).a, 0.0, 1e-7);
  // From a moving acceleration: still at rest with zero acceleration at T.
  ASSERT_EQ(fixed_window_stop(0.4, 0.3, 0.5, p), StopStatus::kOk);
  EXPECT_NEAR(p.sample(0.5 - 1e-12).v, 0.0, 1e-9);
  EXPECT_NEAR(p.sample(0.5 - 1e-12).a, 0.0, 1e-9);
  // A window too short for the limits is flagged, not refused.
  EXPECT_EQ(fixed_window_stop(0.4, 0.0, 0.1, p, 10.0, 10.0), StopStatus::kLimitsExceeded);
  EXPECT_NEAR(p.total, 0.1, 1e-12);
}

TEST(StopProfile, TimeOptimalTakesPointFourSecondsAndEightyMillimetres) {
  StopProfile p;
  ASSERT_EQ(time_optimal_stop(0.4, 0.0, 10.0, 10.0, p), StopStatus::kOk);
  EXPECT_NEAR(p.total, 0.4, 1e-12);
  EXPECT_NEAR(p.distance, 0.08, 1e-12);
  EXPECT_NEAR(integrated_distance(p), 0.08, 1e-6);
  EXPECT_LE(p.peak_deceleration, 10.0);
  // With a deceleration limit that binds: constant-deceleration phase appears.
  ASSERT_EQ(time_optimal_stop(1.0, 0.0, 10.0, 1.0, p), StopStatus::kOk);
  EXPECT_NEAR(p.total, 1.0 / 1.0 + 1.0 / 10.0, 1e-12);
  EXPECT_NEAR(p.peak_deceleration, 1.0, 1e-12);
}

TEST(CartesianStop, DeceleratesAlongTheDirectionWithTheOrientationHeld) {
  TrajectorySample state;
  state.pose.position = Vec3(0.0, 0.5, 1.0);
  state.twist.head<3>() = Vec3(0.0, -0.4, 0.0);
  StopSettings settings;
  settings.profile = StopProfileKind::kFixedWindow;
  settings.window = 0.5;
  settings.jerk_limit = 10.0;
  settings.deceleration_limit = 10.0;
  CartesianStop stop;
  ASSERT_EQ(stop.plan(state, settings, MotionLimits{}), StopStatus::kOk);
  TrajectorySample s;
  stop.sample(1.0, s);
  EXPECT_NEAR((s.pose.position - Vec3(0.0, 0.4, 1.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(s.twist.norm(), 0.0, 1e-12);
  EXPECT_NEAR(rotation_log(s.pose.rotation).norm(), 0.0, 1e-15);
  stop.sample(0.25, s);
  EXPECT_NEAR(s.pose.position.x(), 0.0, 1e-15);
  EXPECT_LT(s.twist.y(), 0.0);
  settings.profile = StopProfileKind::kTimeOptimal;
  ASSERT_EQ(stop.plan(state, settings, MotionLimits{}), StopStatus::kOk);
  EXPECT_NEAR(stop.duration(), 0.4, 1e-12);
}

}  // namespace
}  // namespace cdpr
