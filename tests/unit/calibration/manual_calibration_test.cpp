#include "cdpr/calibration/manual_calibration.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <stdexcept>

namespace cdpr::calibration {
namespace {

// A crude cell at home: each tension follows the torque (667 N per N·m) minus a friction loss,
// with noise; the motors turn while the slack is taken up during the ramp.
struct FakeCell {
  CableVector friction_loss = (CableVector() << 193, 129, 154, 184, 151, 166, 229, 145).finished();  // [N]
  std::mt19937 rng{5};
  ManualCalibrationInput sense(double time, const ManualCalibrationOutput& command, bool lifted) {
    std::normal_distribution<double> noise(0.0, 1.0);
    ManualCalibrationInput in;
    in.time = time;
    for (int i = 0; i < kCableCount; ++i) {
      const double t = std::max(0.0, 666.7 * command.torque_command(i) - friction_loss(i) * (command.torque_command(i) > 0.5 ? 1.0 : 0.0));
      in.tensions(i) = t + noise(rng);
      in.motor_angles(i) = 10.0 + 0.01 * i;
      in.motor_speeds(i) = command.step == ManualCalibrationStep::kRamp ? 0.2 : (lifted ? 0.3 : 0.001);
    }
    in.home_confirmed = time > 0.5;
    return in;
  }
};

TEST(ManualCalibration, RecordsPretensionsAndHomeAngles) {
  ManualCalibrationProcedure procedure("romp");
  FakeCell cell;
  ManualCalibrationOutput out;
  double t = 0.0;
  for (; t < 20.0 && procedure.step() != ManualCalibrationStep::kDone &&
         procedure.step() != ManualCalibrationStep::kAborted;
       t += 0.02) {
    (void)procedure.update(cell.sense(t, out, false), out);
    if (out.step == ManualCalibrationStep::kRamp) {
      EXPECT_TRUE(out.torque_enabled);
      EXPECT_LE(out.torque_command.maxCoeff(), 1.0 + 1e-12);
    }
  }
  ASSERT_EQ(procedure.step(), ManualCalibrationStep::kDone) << to_string(procedure.fault());
  EXPECT_LT(t, 7.0);  // 0.5 wait + 2 ramp + 2 settle windows + 1 record
  const auto record = procedure.record();
  ASSERT_TRUE(record.has_value());
  EXPECT_EQ(record->cell, "romp");
  for (int i = 0; i < kCableCount; ++i) {
    EXPECT_NEAR((*record->calibration_tensions)(i), 666.7 - cell.friction_loss(i), 1.0);
    EXPECT_NEAR((*record->home_motor_angles)(i), 10.0 + 0.01 * i, 1e-12);
  }
  EXPECT_NO_THROW(validate(*record));
}

// Torques held at the confirmation (position control holding the platform at home) are ramped to
// zero first, then the pre-tension ramp starts from zero.
TEST(ManualCalibration, ReleasesTheAppliedTorquesBeforeTheRamp) {
  ManualCalibrationProcedure procedure("romp");
  ManualCalibrationOutput out;
  ManualCalibrationInput in;
  in.home_confirmed = true;
  in.applied_torques = CableVector::Constant(0.75);
  in.applied_torques(2) = 0.9;
  ASSERT_EQ(procedure.update(in, out), ManualCalibrationStep::kRelease);
  EXPECT_NEAR(out.torque_command(2), 0.9, 1e-12);
  in.time = 1.0;  // half of the 2 s release
  ASSERT_EQ(procedure.update(in, out), ManualCalibrationStep::kRelease);
  EXPECT_NEAR(out.torque_command(2), 0.45, 1e-12);
  EXPECT_NEAR(out.torque_command(0), 0.375, 1e-12);
  EXPECT_TRUE(out.torque_enabled);
  in.time = 2.5;  // released, settling on the stops at zero torque
  ASSERT_EQ(procedure.update(in, out), ManualCalibrationStep::kRelease);
  EXPECT_DOUBLE_EQ(out.torque_command.maxCoeff(), 0.0);
  in.time = 3.0;
  ASSERT_EQ(procedure.update(in, out), ManualCalibrationStep::kRamp);
  EXPECT_DOUBLE_EQ(out.torque_command.maxCoeff(), 0.0);
  in.time = 4.0;
  ASSERT_EQ(procedure.update(in, out), ManualCalibrationStep::kRamp);
  EXPECT_NEAR(out.torque_command(5), 0.5, 1e-12);
}

TEST(ManualCalibration, AbortsWhenThePlatformLifts) {
  ManualCalibrationProcedure procedure("romp");
  FakeCell cell;
  ManualCalibrationOutput out;
  for (double t = 0.0; t < 20.0 && procedure.step() != ManualCalibrationStep::kAborted; t += 0.02) {
    (void)procedure.update(cell.sense(t, out, true), out);
  }
  EXPECT_EQ(procedure.fault(), ManualCalibrationFault::kPlatformMoved);
  EXPECT_FALSE(out.torque_enabled);
  EXPECT_TRUE(out.torque_command.isZero());
  EXPECT_FALSE(procedure.record().has_value());
}

TEST(ManualCalibration, OperatorAbortAndInvalidInput) {
  ManualCalibrationProcedure procedure("romp");
  ManualCalibrationOutput out;
  ManualCalibrationInput in;
  in.home_confirmed = true;
  (void)procedure.update(in, out);
  EXPECT_EQ(out.step, ManualCalibrationStep::kRamp);
  in.time = 0.1;
  in.abort = true;
  EXPECT_EQ(procedure.update(in, out), ManualCalibrationStep::kAborted);
  EXPECT_EQ(procedure.fault(), ManualCalibrationFault::kOperatorAbort);

  ManualCalibrationProcedure second("romp");
  ManualCalibrationInput bad;
  bad.tensions(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(second.update(bad, out), ManualCalibrationStep::kAborted);
  EXPECT_EQ(second.fault(), ManualCalibrationFault::kInvalidInput);
}

TEST(CalibrationRecord, ValidationNamesTheField) {
  CalibrationRecord record;
  record.cell = "romp";
  record.calibration_tensions = CableVector::Constant(500.0);
  (*record.calibration_tensions)(3) = -2.0;
  try {
    validate(record);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("calibration_tensions[3]"), std::string::npos);
  }
}

}  // namespace
}  // namespace cdpr::calibration
