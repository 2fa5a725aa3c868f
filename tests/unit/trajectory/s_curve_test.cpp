#include "cdpr/trajectory/s_curve.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace cdpr {
namespace {

constexpr double kRate = 500.0;  // [Hz]

// Samples at 500 Hz and checks limits, continuity and the end state.
void expect_valid(const SCurveInput& in, const SCurveProfile& prof, double v_bound) {
  const double dt = 1.0 / kRate;
  const double tol = 1e-9;
  SCurveState prev = prof.sample(0.0);
  EXPECT_NEAR(prev.p, in.p0, 1e-12);
  EXPECT_NEAR(prev.v, in.v0, 1e-12);
  EXPECT_NEAR(prev.a, in.a0, 1e-12);
  const int n = static_cast<int>(std::ceil(prof.duration * kRate));
  for (int k = 1; k <= n; ++k) {
    const double t = std::min(k * dt, prof.duration);
    const double h = t - (k - 1) * dt;
    const SCurveState s = prof.sample(t);
    ASSERT_LE(std::abs(s.v), v_bound * (1 + 1e-9) + tol) << "t=" << t;
    ASSERT_LE(std::abs(s.a), in.a_max * (1 + 1e-9) + tol) << "t=" << t;
    ASSERT_LE(std::abs(s.j), in.j_max * (1 + 1e-9) + tol) << "t=" << t;
    // Continuity: increments bounded by the next derivative's bound.
    ASSERT_LE(std::abs(s.a - prev.a), in.j_max * h * (1 + 1e-6) + 1e-9) << "t=" << t;
    ASSERT_LE(std::abs(s.v - prev.v), in.a_max * h * (1 + 1e-6) + 1e-9) << "t=" << t;
    ASSERT_LE(std::abs(s.p - prev.p), v_bound * h * (1 + 1e-6) + 1e-9) << "t=" << t;
    prev = s;
  }
  // Just before the end the analytic state must match the exact end state (no jump at T).
  const SCurveState near_end = prof.phase_state[SCurveProfile::kPhases];
  EXPECT_NEAR(near_end.p, in.p1, 1e-9 * std::max(1.0, std::abs(in.p1)));
  EXPECT_NEAR(near_end.v, in.v1, 1e-9);
  EXPECT_NEAR(near_end.a, in.a1, 1e-9);
  const SCurveState end = prof.sample(prof.duration + 1.0);
  EXPECT_EQ(end.p, in.p1);
  EXPECT_EQ(end.v, in.v1);
  EXPECT_EQ(end.a, in.a1);
}

// Brute force over every symmetric bang-bang-jerk rest-to-rest profile (jerk time, constant
// acceleration time on a fine grid; the cruise fills the distance): the minimum duration.
double brute_force_min_duration(double D, double vm, double am, double jm) {
  double best = 1e300;
  const int n = 1500;
  const double t1_max = am / jm;
  for (int i = 1; i <= n; ++i) {
    const double t1 = t1_max * i / n;
    const double ap = jm * t1;
    // With constant-acceleration time t2: v_peak = ap (t1 + t2), D_acc = v_peak (2 t1 + t2) / 2.
    const double t2_max = std::max(0.0, (vm - ap * t1) / ap);
    for (int k = 0; k <= n; ++k) {
      const double t2 = (i == n ? t2_max * k / n : 0.0);
      const double vp = ap * (t1 + t2);
      if (vp > vm * (1 + 1e-12)) break;
      const double d_acc = vp * (2 * t1 + t2) / 2;
      if (2 * d_acc > D) break;
      const double t4 = (D - 2 * d_acc) / vp;
      best = std::min(best, 2 * (2 * t1 + t2) + t4);
      if (i != n) break;
    }
  }
  return best;
}

TEST(SCurve, RestToRestRespectsLimitsAndIsMinimal) {
  struct Case { double D, vm, am, jm; const char* regime; };
  const Case cases[] = {
      {2.0, 1.0, 0.5, 1.0, "cruise and a_max"},
      {0.2, 1.0, 0.5, 1.0, "no cruise, no constant acceleration"},
      {0.6, 1.0, 0.5, 1.0, "no cruise, a_max reached"},
      {3.0, 0.2, 0.5, 1.0, "cruise, a_max not reached"},
      {1.4, 0.1, 0.2, 1.0, "ROWC cleaning line"},
  };
  for (const Case& c : cases) {
    SCurveInput in;
    in.p1 = c.D;
    in.v_max = c.vm;
    in.a_max = c.am;
    in.j_max = c.jm;
    SCurveProfile prof;
    ASSERT_EQ(plan_s_curve(in, prof), SCurveResult::kOk) << c.regime;
    expect_valid(in, prof, c.vm);
    const double brute = brute_force_min_duration(c.D, c.vm, c.am, c.jm);
    EXPECT_LE(prof.duration, brute + 1e-9) << c.regime;
    EXPECT_GT(prof.duration, brute - 2e-3 * brute) << c.regime;  // grid resolution
  }
}

TEST(SCurve, KnownAnalyticDurations) {
  // 0.2 m, a = 0.5, j = 1: triangular acceleration, v_p = (D^2 j / 4)^(1/3), T = 4 sqrt(v_p / j).
  SCurveInput in;
  in.p1 = 0.2;
  in.v_max = 1.0;
  in.a_max = 0.5;
  in.j_max = 1.0;
  SCurveProfile prof;
  ASSERT_EQ(plan_s_curve(in, prof), SCurveResult::kOk);
  const double vp = std::cbrt(0.04 / 4.0);
  EXPECT_NEAR(prof.duration, 4.0 * std::sqrt(vp), 1e-12);
  EXPECT_NEAR(prof.cruise_velocity, vp, 1e-12);
  EXPECT_EQ(prof.phase_duration[1], 0.0);
  EXPECT_EQ(prof.phase_duration[3], 0.0);
  // Long move: T = D / v + v / a + a / j.
  in.p1 = 5.0;
  ASSERT_EQ(plan_s_curve(in, prof), SCurveResult::kOk);
  EXPECT_NEAR(prof.duration, 5.0 / 1.0 + 1.0 / 0.5 + 0.5 / 1.0, 1e-12);
}

TEST(SCurve, NegativeDisplacementMirrors) {
  SCurveInput in;
  in.p0 = 1.0;
  in.p1 = -0.5;
  in.v_max = 0.8;
  in.a_max = 0.5;
  in.j_max = 2.0;
  SCurveProfile prof;
  ASSERT_EQ(plan_s_curve(in, prof), SCurveResult::kOk);
  expect_valid(in, prof, 0.8);
  EXPECT_LT(prof.sample(0.5 * prof.duration).v, 0.0);
}

TEST(SCurve, GeneralBoundaryStatesReachEndWithinLimits) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int i = 0; i < 300; ++i) {
    SCurveInput in;
    in.v_max = 1.0;
    in.a_max = 0.5 + 0.5 * std::abs(u(rng));
    in.j_max = 1.0 + 2.0 * std::abs(u(rng));
    in.p0 = u(rng);
    in.p1 = in.p0 + 2.0 * u(rng);
    in.v0 = 0.9 * u(rng);
    in.v1 = 0.9 * u(rng);
    in.a0 = in.a_max * u(rng);
    in.a1 = in.a_max * u(rng);
    SCurveProfile prof;
    ASSERT_EQ(plan_s_curve(in, prof), SCurveResult::kOk);
    // A boundary acceleration pointing outwards makes an overshoot of v0 + a0^2 / (2 j)
    // unavoidable; otherwise |v| <= v_max.
    const double inherent0 = std::abs(in.v0 + in.a0 * std::abs(in.a0) / (2 * in.j_max));
    const double inherent1 = std::abs(in.v1 - in.a1 * std::abs(in.a1) / (2 * in.j_max));
    expect_valid(in, prof, std::max({in.v_max, inherent0, inherent1}) * (1 + 1e-7));
    ++checked;
  }
  EXPECT_EQ(checked, 300);
}

TEST(SCurve, PrescribedDurationIsMetWithinLimits) {
  SCurveInput in;
  in.p1 = 0.2;
  in.v_max = 1.0;
  in.a_max = 0.5;
  in.j_max = 1.0;
  in.duration = 4.0;
  SCurveProfile prof;
  ASSERT_EQ(plan_s_curve(in, prof), SCurveResult::kOk);
  EXPECT_NEAR(prof.duration, 4.0, 1e-9);
  expect_valid(in, prof, 1.0);
  EXPECT_LT(prof.cruise_velocity, 0.06);
  in.duration = 1.0;  // below the minimum 1.855 s
  EXPECT_EQ(plan_s_curve(in, prof), SCurveResult::kDurationTooShort);
  // Zero distance: hold.
  in.p1 = 0.0;
  in.duration = 2.0;
  ASSERT_EQ(plan_s_curve(in, prof), SCurveResult::kOk);
  EXPECT_NEAR(prof.duration, 2.0, 1e-12);
  // From a moving state.
  in.p1 = 1.0;
  in.v0 = 0.3;
  in.duration = 6.0;
  ASSERT_EQ(plan_s_curve(in, prof), SCurveResult::kOk);
  EXPECT_NEAR(prof.duration, 6.0, 1e-6);
  expect_valid(in, prof, 1.0);
}

TEST(SCurve, RejectsInvalidInput) {
  SCurveInput in;
  in.p1 = 1.0;
  in.v_max = 1.0;
  in.a_max = 0.5;
  in.j_max = 0.0;
  SCurveProfile prof;
  EXPECT_EQ(plan_s_curve(in, prof), SCurveResult::kInvalidInput);
  in.j_max = 1.0;
  in.a0 = 0.8;  // > a_max
  EXPECT_EQ(plan_s_curve(in, prof), SCurveResult::kInvalidInput);
  in.a0 = 0.0;
  in.p1 = std::nan("");
  EXPECT_EQ(plan_s_curve(in, prof), SCurveResult::kInvalidInput);
}

TEST(SCurve, ReachableVelocityMatchesDistance) {
  const double v = reachable_velocity(0.1, 0.05, 1.0, 0.5, 1.0);
  EXPECT_NEAR(velocity_change_distance(0.1, v, 0.5, 1.0), 0.05, 1e-12);
  EXPECT_EQ(reachable_velocity(0.1, 100.0, 0.7, 0.5, 1.0), 0.7);
}

}  // namespace
}  // namespace cdpr
