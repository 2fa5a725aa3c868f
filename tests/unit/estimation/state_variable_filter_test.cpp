// StateVariableFilter: derivatives of closed-form motions (rest, ramp, parabola, sine against the
// continuous transfer function), the noise gain w^2 sigma, reset, option checks, no allocation.
#include "cdpr/estimation/state_variable_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <stdexcept>

namespace cdpr {
namespace {

constexpr double kPeriod = 0.002;  // [s] 500 Hz

// Runs `n` samples of u(t) = f(k T) and returns the last output.
template <typename F>
StateVariableFilterOutput run(StateVariableFilter& filter, int n, F f) {
  StateVariableFilterOutput out;
  for (int k = 0; k < n; ++k) filter.update(f(k * kPeriod), out);
  return out;
}

TEST(StateVariableFilter, AtRestEverythingStaysPut) {
  StateVariableFilter filter({.cutoff = 2.0, .damping = 0.7, .period = kPeriod});
  const Vec3 p(0.3, -1.2, 1.5);
  const StateVariableFilterOutput out = run(filter, 500, [&](double) { return p; });
  EXPECT_LT((out.position - p).norm(), 1e-12);
  EXPECT_LT(out.velocity.norm(), 1e-12);
  EXPECT_LT(out.acceleration.norm(), 1e-12);
}

TEST(StateVariableFilter, FirstSampleInitialisesWithoutTransient) {
  StateVariableFilter filter;
  StateVariableFilterOutput out;
  filter.update(Vec3(1.0, 2.0, 3.0), out);
  EXPECT_TRUE(filter.initialized());
  EXPECT_EQ(out.position, Vec3(1.0, 2.0, 3.0));
  EXPECT_EQ(out.velocity, Vec3::Zero());
  EXPECT_EQ(out.acceleration, Vec3::Zero());
  filter.update(Vec3(1.0, 2.0, 3.0), out);
  EXPECT_LT(out.acceleration.norm(), 1e-12);
}

TEST(StateVariableFilter, TracksAConstantVelocity) {
  StateVariableFilter filter({.cutoff = 2.0, .damping = 0.7, .period = kPeriod});
  const Vec3 v(0.1, -0.05, 0.2);  // [m/s]
  const StateVariableFilterOutput out = run(filter, 3000, [&](double t) { return Vec3(v * t); });  // 6 s
  EXPECT_LT((out.velocity - v).norm(), 1e-6);
  EXPECT_LT(out.acceleration.norm(), 1e-5);
}

TEST(StateVariableFilter, TracksAConstantAcceleration) {
  StateVariableFilter filter({.cutoff = 2.0, .damping = 0.7, .period = kPeriod});
  const Vec3 a(0.0, 0.3, -0.2);  // [m/s^2]
  const StateVariableFilterOutput out = run(filter, 3000, [&](double t) { return Vec3(0.5 * a * t * t); });
  EXPECT_LT((out.acceleration - a).norm(), 1e-6);
  EXPECT_LT((out.velocity - a * (2999 * kPeriod)).norm(), 0.2 * a.norm());  // lags by about 2 zeta / w
}

// Steady-state amplitude of xddot for u = A sin(2 pi f t) against |s^2 H(s)| of the continuous filter.
TEST(StateVariableFilter, SineAccelerationMatchesTheContinuousTransferFunction) {
  const double fc = 2.0;
  const double zeta = 0.7;
  for (const double f : {0.33, 2.0, 2.6}) {
    StateVariableFilter filter({.cutoff = fc, .damping = zeta, .period = kPeriod});
    const double A = 0.02;  // [m]
    const double w = 2.0 * std::numbers::pi * f;
    StateVariableFilterOutput out;
    double peak = 0.0;
    const int settle = 2500;  // 5 s
    const int periods = static_cast<int>(std::ceil(3.0 / f / kPeriod));
    for (int k = 0; k < settle + periods; ++k) {
      filter.update(Vec3(0.0, 0.0, A * std::sin(w * k * kPeriod)), out);
      if (k >= settle) peak = std::max(peak, std::abs(out.acceleration.z()));
    }
    const double wc = 2.0 * std::numbers::pi * fc;
    const std::complex<double> s(0.0, w);
    const double gain = std::abs(wc * wc / (s * s + 2.0 * zeta * wc * s + wc * wc));
    const double expected = A * w * w * gain;  // [m/s^2]
    EXPECT_NEAR(peak, expected, 0.03 * expected) << "f = " << f << " Hz";
  }
}

TEST(StateVariableFilter, WhitePositionNoiseGivesAboutOmegaSquaredSigma) {
  const double fc = 2.0;
  StateVariableFilter filter({.cutoff = fc, .damping = 0.7, .period = kPeriod});
  std::mt19937 rng(42);
  const double sigma = 7e-5;  // [m]
  std::normal_distribution<double> noise(0.0, sigma);
  StateVariableFilterOutput out;
  double sum2 = 0.0;
  int n = 0;
  for (int k = 0; k < 20000; ++k) {
    filter.update(Vec3(noise(rng), noise(rng), noise(rng)), out);
    if (k > 1000) {
      sum2 += out.acceleration.z() * out.acceleration.z();
      ++n;
    }
  }
  const double wc = 2.0 * std::numbers::pi * fc;
  const double std_acc = std::sqrt(sum2 / n);
  EXPECT_GT(std_acc, 0.9 * wc * wc * sigma);
  EXPECT_LT(std_acc, 1.5 * wc * wc * sigma);
  EXPECT_LT(std_acc, 0.02);  // [m/s^2] far below a 0.2-0.3 m/s^2 validity limit
}

TEST(StateVariableFilter, ResetForgetsTheMotion) {
  StateVariableFilter filter;
  (void)run(filter, 500, [](double t) { return Vec3(0.0, 0.0, 0.1 * t); });
  filter.reset();
  EXPECT_FALSE(filter.initialized());
  StateVariableFilterOutput out;
  filter.update(Vec3(5.0, 0.0, 0.0), out);
  EXPECT_EQ(out.position, Vec3(5.0, 0.0, 0.0));
  EXPECT_EQ(out.velocity, Vec3::Zero());
}

TEST(StateVariableFilter, RejectsBadOptions) {
  EXPECT_THROW(StateVariableFilter({.cutoff = 0.0}), std::invalid_argument);
  EXPECT_THROW(StateVariableFilter({.cutoff = 2.0, .damping = -1.0}), std::invalid_argument);
  EXPECT_THROW(StateVariableFilter({.cutoff = 2.0, .damping = 0.7, .period = 0.0}), std::invalid_argument);
  EXPECT_THROW(StateVariableFilter({.cutoff = 200.0, .damping = 0.7, .period = kPeriod}), std::invalid_argument);
}

TEST(StateVariableFilter, UpdateDoesNotAllocate) {
  StateVariableFilter filter;
  StateVariableFilterOutput out;
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 0; k < 100; ++k) filter.update(Vec3(0.0, 0.0, 0.001 * k), out);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_GT(out.velocity.z(), 0.0);
}

}  // namespace
}  // namespace cdpr
