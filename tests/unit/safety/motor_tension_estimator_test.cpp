// Tensions from the drives (cells without force sensors): the motor model solved for the cable
// tension against a finely integrated motor whose cable tension is known.
#include "cdpr/safety/motor_tension_estimator.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

#include "cdpr/test/test_cells.hpp"
#include "motor_simulation.hpp"

namespace cdpr {
namespace {

constexpr int kCable = 1;  // ROWC cable 2, a lower cable

struct Bench {
  explicit Bench(double qdot0) : cell(test::cell("rowc")), motor(cell, kCable, qdot0), estimator(cell) {}
  // One period with torque tau and true tension t; returns the estimator's status.
  MotorTensionStatus step(double tau, double t) {
    motor.step(tau, t);
    CableVector torque = CableVector::Zero();
    CableVector qdot = CableVector::Zero();
    torque(kCable) = motor.tau;
    qdot(kCable) = motor.qdot;
    return estimator.update(motor.stamp_ns, torque, qdot, estimate);
  }
  [[nodiscard]] double raw() const { return motor.tau / motor.drive.length_per_radian(); }  // tau N / r_w

  const CellModel& cell;
  test::MotorSimulation motor;
  MotorTensionEstimator estimator;
  CableVector estimate = CableVector::Zero();
};

TEST(MotorTensionEstimator, OptionsFromTheCell) {
  const MotorTensionOptions o = MotorTensionOptions::from_cell(test::cell("rowc"));
  EXPECT_DOUBLE_EQ(o.friction_sign_speed, 0.5);
  EXPECT_DOUBLE_EQ(o.max_gap, 0.006);  // 3 periods at 500 Hz
}

TEST(MotorTensionEstimator, RemovesTheFrictionTheControlCompensates) {
  // A cable paying out at -2 rad/s (8 mm/s of cable) held at 16.25 N (t_min + the friction margin):
  // the torque carries -F_c - F_v qdot, so tau N / r_w reads 9.9 N; the model gives the tension.
  Bench b(-2.0);
  const double t = 16.25;
  for (int k = 0; k < 20; ++k) {
    const double tau = b.motor.steady_torque(t);
    const MotorTensionStatus s = b.step(tau, t);
    if (k == 0) {
      EXPECT_EQ(s, MotorTensionStatus::kNoAcceleration);  // no qddot from one sample
      continue;
    }
    ASSERT_EQ(s, MotorTensionStatus::kOk);
    EXPECT_NEAR(b.estimate(kCable), t, 0.05) << k;  // tanh(-4) = -0.9993: 4 mN of friction left
    EXPECT_NEAR(b.raw(), t - 6.25 - 0.125, 1e-9);
  }
}

TEST(MotorTensionEstimator, TorqueStepAccelerationIsNotATensionChange) {
  // The jet switched off at a stop: the commanded tension steps down by 26 N for 5 periods (the
  // motor inertia takes the difference) while the cable keeps its 36 N.
  Bench b(-1.0);
  const double t = 36.0;
  for (int k = 0; k < 10; ++k) {
    (void)b.step(b.motor.steady_torque(t), t);
  }
  const double rho = b.motor.drive.length_per_radian();
  for (int k = 0; k < 5; ++k) {
    const double tau = b.motor.steady_torque(t) - rho * 26.0;
    ASSERT_EQ(b.step(tau, t), MotorTensionStatus::kOk);
    EXPECT_LT(b.raw(), 11.0);  // what tau N / r_w would report
    EXPECT_NEAR(b.estimate(kCable), t, 0.6) << k;
    EXPECT_LT(b.estimator.acceleration()(kCable), -300.0) << "[rad/s^2] the motor runs away";
  }
}

TEST(MotorTensionEstimator, BreakShowsThroughTheInertia) {
  // Held at rest at 40 N, the cable breaks: the torque is unchanged (the controller has not
  // reacted yet), the unloaded motor accelerates: the model reads the lost tension at once.
  Bench b(0.0);
  const double rho = b.motor.drive.length_per_radian();
  for (int k = 0; k < 10; ++k) {
    (void)b.step(rho * 40.0, 40.0);
    if (k > 0) {
      EXPECT_NEAR(b.estimate(kCable), 40.0, 1e-9);
    }
  }
  ASSERT_EQ(b.step(rho * 40.0, 0.0), MotorTensionStatus::kOk);
  EXPECT_NEAR(b.raw(), 40.0, 1e-9);
  EXPECT_LT(b.estimate(kCable), 3.0) << "[N] estimate right after the break";
  ASSERT_EQ(b.step(rho * 40.0, 0.0), MotorTensionStatus::kOk);
  EXPECT_NEAR(b.estimate(kCable), 0.0, 0.5);
}

TEST(MotorTensionEstimator, SkippedSamplesGiveNoAcceleration) {
  Bench b(-2.0);
  for (int k = 0; k < 3; ++k) {
    (void)b.step(b.motor.steady_torque(20.0), 20.0);
  }
  // Two DriveStates missed: 6 ms is still a usable interval (max_gap 3 periods) ...
  b.motor.step(b.motor.steady_torque(20.0), 20.0);
  b.motor.step(b.motor.steady_torque(20.0), 20.0);
  EXPECT_EQ(b.step(b.motor.steady_torque(20.0), 20.0), MotorTensionStatus::kOk);
  EXPECT_NEAR(b.estimate(kCable), 20.0, 0.05);
  // ... 8 ms is not; the next regular sample is usable again.
  for (int k = 0; k < 3; ++k) {
    b.motor.step(b.motor.steady_torque(20.0), 20.0);
  }
  EXPECT_EQ(b.step(b.motor.steady_torque(20.0), 20.0), MotorTensionStatus::kNoAcceleration);
  EXPECT_EQ(b.step(b.motor.steady_torque(20.0), 20.0), MotorTensionStatus::kOk);
  // A repeated stamp is no new sample.
  CableVector torque = CableVector::Zero();
  CableVector qdot = CableVector::Zero();
  CableVector t = CableVector::Zero();
  EXPECT_EQ(b.estimator.update(b.motor.stamp_ns, torque, qdot, t), MotorTensionStatus::kNoAcceleration);
  b.estimator.reset();
  EXPECT_EQ(b.step(b.motor.steady_torque(20.0), 20.0), MotorTensionStatus::kNoAcceleration);
}

TEST(MotorTensionEstimator, UpdateAllocatesNothing) {
  Bench b(-2.0);
  (void)b.step(b.motor.steady_torque(20.0), 20.0);
  b.motor.step(b.motor.steady_torque(20.0), 20.0);
  CableVector torque = CableVector::Constant(b.motor.tau);
  CableVector qdot = CableVector::Constant(b.motor.qdot);
  Eigen::internal::set_is_malloc_allowed(false);
  const MotorTensionStatus s = b.estimator.update(b.motor.stamp_ns, torque, qdot, b.estimate);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(s, MotorTensionStatus::kOk);
}

TEST(MotorTensionEstimator, OptionsOutOfRangeAreConfigurationErrors) {
  const CellModel& cell = test::cell("rowc");
  MotorTensionOptions o = MotorTensionOptions::from_cell(cell);
  o.max_gap = 0.0;
  EXPECT_THROW((MotorTensionEstimator{cell, o}), std::invalid_argument);
  o = MotorTensionOptions::from_cell(cell);
  o.friction_sign_speed = -1.0;
  try {
    const MotorTensionEstimator e(cell, o);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("friction_sign_speed = -1"), std::string::npos) << error.what();
  }
  CellModel broken = cell;
  broken.drives[3].winch_radius = 0.0;
  EXPECT_THROW(MotorTensionEstimator{broken}, std::invalid_argument);
}

}  // namespace
}  // namespace cdpr
