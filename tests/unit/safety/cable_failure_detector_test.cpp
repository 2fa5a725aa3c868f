// Cable-failure detection: a sudden tension loss, not a slow decrease, not noise, not slack.
#include "cdpr/safety/cable_failure_detector.hpp"

#include <gtest/gtest.h>

#include <random>

#include "cdpr/safety/motor_tension_estimator.hpp"
#include "cdpr/test/test_cells.hpp"
#include "motor_simulation.hpp"

namespace cdpr {
namespace {

constexpr std::int64_t kPeriodNs = 2'000'000;  // 500 Hz

struct Detector {
  explicit Detector(const CellModel& cell)
      : detector(CableFailureOptions::from_cell(cell), cell.control.rate) {
    usable.fill(true);
  }
  CableFailureResult feed(const CableVector& t) {
    CableFailureResult r;
    stamp += kPeriodNs;
    detector.update(stamp, t, usable, r);
    return r;
  }
  CableFailureDetector detector;
  std::array<bool, kCableCount> usable{};
  std::int64_t stamp = 5'000'000'000;
};

TEST(CableFailureDetector, DefaultsFromTheCell) {
  const CableFailureOptions romp = CableFailureOptions::from_cell(test::cell("romp"));
  EXPECT_DOUBLE_EQ(romp.threshold, 25.0);  // the slack alarm
  EXPECT_DOUBLE_EQ(romp.min_reference, 100.0);
  EXPECT_DOUBLE_EQ(romp.drop_fraction, 0.5);
  EXPECT_DOUBLE_EQ(romp.window, 0.02);
  EXPECT_DOUBLE_EQ(CableFailureOptions::from_cell(test::cell("rowc")).threshold, 5.0);
}

TEST(CableFailureDetector, SuddenLossIsDetectedOnTheRightCable) {
  const CellModel& cell = test::cell("romp");
  Detector d(cell);
  CableVector t = cell.calibration_tensions;
  for (int k = 0; k < 20; ++k) {
    EXPECT_FALSE(d.feed(t).failed[5]);
  }
  // The cable unloads over 3 cycles (6 ms), as an elastic cable snapping.
  const double t0 = t(5);
  t(5) = 0.6 * t0;
  EXPECT_FALSE(d.feed(t).failed[5]);
  t(5) = 0.2 * t0;
  EXPECT_FALSE(d.feed(t).failed[5]);  // 100 N: still above the 25 N threshold
  t(5) = 2.0;
  const CableFailureResult r = d.feed(t);
  EXPECT_TRUE(r.failed[5]);
  EXPECT_TRUE(r.detected[5]);
  EXPECT_DOUBLE_EQ(r.reference(5), t0);
  for (int i = 0; i < kCableCount; ++i) {
    if (i != 5) {
      EXPECT_FALSE(r.failed[static_cast<std::size_t>(i)]) << i;
    }
  }
  // The condition stays until the cable is re-tensioned, but is detected once.
  const CableFailureResult later = d.feed(t);
  EXPECT_TRUE(later.failed[5]);
  EXPECT_FALSE(later.detected[5]);
  t(5) = 300.0;
  EXPECT_FALSE(d.feed(t).failed[5]);
}

TEST(CableFailureDetector, SlowDecreaseToZeroIsNotAFailure) {
  const CellModel& cell = test::cell("romp");
  Detector d(cell);
  CableVector t = cell.calibration_tensions;
  const double t0 = t(0);
  for (int k = 0; k <= 250; ++k) {  // 500 ms from 474 N to 0: 19 N per 20 ms window
    t(0) = t0 * (1.0 - k / 250.0);
    ASSERT_FALSE(d.feed(t).failed[0]) << k;
  }
}

TEST(CableFailureDetector, TheSameLossOver200msIsNotSudden) {
  // A linear fall to zero over T trips iff the tension one window before the end,
  // t0 * window / T, is at least min_reference (100 N on ROMP): T <= 103 ms for 513 N, i.e. the
  // detector asks for a fall faster than min_reference / window = 5 kN/s into the threshold.
  const CellModel& cell = test::cell("romp");
  Detector d(cell);
  CableVector t = cell.calibration_tensions;
  const double t0 = t(2);
  for (int k = 0; k < 10; ++k) {
    (void)d.feed(t);
  }
  bool failed = false;
  for (int k = 1; k <= 100; ++k) {
    t(2) = t0 * (1.0 - k / 100.0);
    failed = failed || d.feed(t).failed[2];
  }
  EXPECT_FALSE(failed);
  // ... whereas over 16 ms it is.
  Detector fast(cell);
  t = cell.calibration_tensions;
  for (int k = 0; k < 10; ++k) {
    (void)fast.feed(t);
  }
  for (int k = 1; k <= 8; ++k) {
    t(2) = t0 * (1.0 - k / 8.0);
    failed = failed || fast.feed(t).failed[2];
  }
  EXPECT_TRUE(failed);
}

// The pick of M2 on ROMP (off-axis centre of mass): cable 4 from 152 N to 47 N within 20 ms. A
// sudden loss of 69 %, but the cable stays taut (above the 25 N slack alarm): no failure.
TEST(CableFailureDetector, SuddenRedistributionThatLeavesTheCableTautIsNotAFailure) {
  const CellModel& cell = test::cell("romp");
  Detector d(cell);
  CableVector t = cell.calibration_tensions;
  t(4) = 152.0;
  for (int k = 0; k < 20; ++k) {
    ASSERT_FALSE(d.feed(t).failed[4]);
  }
  for (int k = 1; k <= 10; ++k) {  // 20 ms
    t(4) = 152.0 - (152.0 - 47.0) * k / 10.0;
    ASSERT_FALSE(d.feed(t).failed[4]) << k;
  }
  for (int k = 0; k < 50; ++k) {
    ASSERT_FALSE(d.feed(t).failed[4]);
  }
  // The same fall within 20 ms into slack (3 N) is a failure.
  Detector broken(cell);
  t(4) = 152.0;
  for (int k = 0; k < 20; ++k) (void)broken.feed(t);
  bool failed = false;
  for (int k = 1; k <= 10; ++k) {
    t(4) = 152.0 - (152.0 - 3.0) * k / 10.0;
    failed = failed || broken.feed(t).failed[4];
  }
  EXPECT_TRUE(failed);
}

TEST(CableFailureDetector, LowButSteadyTensionIsSlackNotFailure) {
  const CellModel& cell = test::cell("romp");
  Detector d(cell);
  CableVector t = cell.calibration_tensions;
  t(4) = 10.0;  // below the slack alarm 25 N, steady
  for (int k = 0; k < 100; ++k) {
    ASSERT_FALSE(d.feed(t).failed[4]);
  }
  t(4) = 0.0;  // from an already slack cable: no reference, no failure
  EXPECT_FALSE(d.feed(t).failed[4]);
}

TEST(CableFailureDetector, SensorNoiseNeverTrips) {
  const CellModel& cell = test::cell("romp");  // sigma 5 N
  Detector d(cell);
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 3.0 * cell.force_sensors.noise_sigma);
  for (int k = 0; k < 5000; ++k) {
    CableVector t = cell.calibration_tensions;
    for (int i = 0; i < kCableCount; ++i) {
      t(i) += noise(rng);
    }
    const CableFailureResult r = d.feed(t);
    for (bool f : r.failed) {
      ASSERT_FALSE(f) << k;
    }
  }
}

TEST(CableFailureDetector, UnusableSamplesAreSkipped) {
  const CellModel& cell = test::cell("rowc");
  Detector d(cell);
  CableVector t = cell.calibration_tensions;
  for (int k = 0; k < 10; ++k) {
    (void)d.feed(t);
  }
  d.usable[3] = false;
  t(3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(d.feed(t).failed[3]);
  d.usable[3] = true;
  t(3) = 0.5;
  EXPECT_TRUE(d.feed(t).failed[3]);  // 70.6 N -> 0.5 N
}

// ROWC has no force sensors: the detector sees tensions from the drives. A finely integrated motor
// whose cable tension is known feeds both the motor-model estimate (motor_tension_estimator.hpp,
// what cdpr-safety uses) and the plain tau N / r_w. The incident measured in the fault suite (a
// torque step when the water jet is switched off at a soft stop, the cable keeping its tension)
// tripped the detector on tau N / r_w; with the motor model it does not, and a real break is seen.
struct TorqueFed {
  static constexpr int kCable = 3;  // ROWC cable 4
  explicit TorqueFed(double qdot0)
      : cell(test::cell("rowc")), motor(cell, kCable, qdot0), estimator(cell), model(cell), raw(cell) {}
  // One period: torque tau [N·m], true tension t [N]; feeds both detectors.
  void step(double tau, double t) {
    motor.step(tau, t);
    CableVector torque = CableVector::Zero();
    CableVector qdot = CableVector::Zero();
    torque(kCable) = motor.tau;
    qdot(kCable) = motor.qdot;
    CableVector estimate = CableVector::Constant(30.0);
    const bool ok = estimator.update(motor.stamp_ns, torque, qdot, estimate) == MotorTensionStatus::kOk;
    CableVector plain = CableVector::Constant(30.0);
    plain(kCable) = motor.tau / motor.drive.length_per_radian();
    for (int i = 0; i < kCableCount; ++i) {
      if (i != kCable) {
        estimate(i) = 30.0;
      }
    }
    model.usable.fill(ok);
    model_result = model.feed(estimate);
    raw_result = raw.feed(plain);
    last_estimate = estimate(kCable);
    model_failed = model_failed || model_result.failed[kCable];
    raw_failed = raw_failed || raw_result.failed[kCable];
  }
  const CellModel& cell;
  test::MotorSimulation motor;
  MotorTensionEstimator estimator;
  Detector model;
  Detector raw;
  CableFailureResult model_result;
  CableFailureResult raw_result;
  double last_estimate = 0.0;
  bool model_failed = false;
  bool raw_failed = false;
};

TEST(CableFailureDetector, TorqueStepOnMotorModelTensionsIsNoFailure) {
  TorqueFed f(-1.0);  // paying out at 4 mm/s of cable
  const double t = 36.0;
  for (int k = 0; k < 20; ++k) {
    f.step(f.motor.steady_torque(t), t);
  }
  ASSERT_FALSE(f.model_failed);
  ASSERT_FALSE(f.raw_failed);
  const double rho = f.motor.drive.length_per_radian();
  for (int k = 0; k < 5; ++k) {  // 10 ms of -26 N commanded, the cable keeps 36 N
    f.step(f.motor.steady_torque(t) - rho * 26.0, t);
  }
  for (int k = 0; k < 20; ++k) {
    f.step(f.motor.steady_torque(t), t);
  }
  EXPECT_FALSE(f.model_failed) << "false cable failure on the motor-model tensions";
  EXPECT_TRUE(f.raw_failed) << "tau N / r_w: the step reads as a sudden loss (the former false detection)";
  EXPECT_NEAR(f.last_estimate, t, 0.5);
}

TEST(CableFailureDetector, BreakOnMotorModelTensionsIsDetectedAtOnce) {
  TorqueFed f(0.0);  // at rest, 40 N
  const double rho = f.motor.drive.length_per_radian();
  for (int k = 0; k < 20; ++k) {
    f.step(rho * 40.0, 40.0);
  }
  ASSERT_FALSE(f.model_failed);
  f.step(rho * 40.0, 0.0);  // broken; the torque has not changed yet
  EXPECT_TRUE(f.model_result.detected[TorqueFed::kCable]) << "estimate " << f.last_estimate << " N";
  EXPECT_DOUBLE_EQ(f.model_result.reference(TorqueFed::kCable), 40.0);
  for (int k = 0; k < 10; ++k) {
    f.step(rho * 40.0, 0.0);
  }
  EXPECT_TRUE(f.model_result.failed[TorqueFed::kCable]);
  EXPECT_FALSE(f.raw_failed) << "tau N / r_w does not see a break at all";
}

TEST(CableFailureDetector, OptionsOutOfRangeAreRejected) {
  CableFailureOptions o = CableFailureOptions::from_cell(test::cell("romp"));
  o.drop_fraction = 1.5;
  EXPECT_THROW(CableFailureDetector(o, 500.0), std::invalid_argument);
  o = CableFailureOptions::from_cell(test::cell("romp"));
  o.window = 0.05;  // 100 samples at 2 kHz
  EXPECT_THROW(CableFailureDetector(o, 2000.0), std::invalid_argument);
  EXPECT_NO_THROW(CableFailureDetector(o, 500.0));
}

}  // namespace
}  // namespace cdpr
