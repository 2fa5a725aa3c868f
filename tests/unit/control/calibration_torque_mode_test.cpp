// The guard of the calibration torque mode (calibration_torque_mode.hpp): entry conditions, the
// sticky refusal of a session, and every way back to position control.
#include "cdpr/control/calibration_torque_mode.hpp"

#include <gtest/gtest.h>

#include "cdpr/test/test_cells.hpp"

namespace cdpr {
namespace {

using State = CalibrationModeState;
using Refusal = CalibrationRefusalCode;

CalibrationTorqueRequest request(std::uint32_t session, double tau, bool active = true) {
  CalibrationTorqueRequest r;
  r.session = session;
  r.active = active;
  r.tau = CableVector::Constant(tau);
  return r;
}

CalibrationCycleState running() {
  CalibrationCycleState s;
  s.drives_run = true;
  return s;
}

struct CalibrationTorqueModeTest : ::testing::Test {
  CalibrationTorqueMode mode{CalibrationTorqueLimits::from_cell(test::cell("romp"))};

  // Enters torque mode with session `session` at time `t`.
  void enter(std::uint32_t session, double t) {
    const auto r = request(session, 1.0);
    ASSERT_EQ(mode.update(t, &r, running()), State::kCheckHome);
    ASSERT_EQ(mode.confirm_home(t, true), State::kTorque);
  }
};

TEST(CalibrationTorqueLimits, TheLargestTorqueHoldsThePlanningMaximumTension) {
  // ROMP: 2667 N * 0.060 m / 40 = 4.0 N·m; ROWC: 150 N * 0.040 m / 5 = 1.2 N·m.
  EXPECT_NEAR(CalibrationTorqueLimits::from_cell(test::cell("romp")).max_torque, 4.0005, 1e-3);
  EXPECT_NEAR(CalibrationTorqueLimits::from_cell(test::cell("rowc")).max_torque, 1.2, 1e-9);
  EXPECT_NEAR(CalibrationTorqueLimits::from_cell(test::cell("romp")).guard_motor_speed, 0.01 / 1.5e-3, 1e-9);
}

TEST_F(CalibrationTorqueModeTest, AnEntryAtHomeAppliesTheRequestedTorquesUntilTheRequestsStop) {
  EXPECT_EQ(mode.state(), State::kPosition);
  enter(7, 0.0);
  EXPECT_DOUBLE_EQ(mode.torque()(3), 1.0);
  const auto r = request(7, 1.5);
  EXPECT_EQ(mode.update(0.1, &r, running()), State::kTorque);
  EXPECT_DOUBLE_EQ(mode.torque()(0), 1.5);
  EXPECT_EQ(mode.update(0.25, nullptr, running()), State::kTorque);  // within 0.2 s of the last
  EXPECT_FALSE(mode.left_torque_mode());
  EXPECT_EQ(mode.update(0.31, nullptr, running()), State::kPosition);
  EXPECT_TRUE(mode.left_torque_mode());
  EXPECT_EQ(mode.refusal(), Refusal::kRequestLost);
  EXPECT_EQ(mode.update(0.32, nullptr, running()), State::kPosition);
  EXPECT_FALSE(mode.left_torque_mode());  // only in the cycle it ended
  EXPECT_DOUBLE_EQ(mode.torque().norm(), 0.0);
}

TEST_F(CalibrationTorqueModeTest, ARefusedSessionStaysRefusedAndANewSessionMayEnter) {
  const auto r = request(3, 1.0);
  ASSERT_EQ(mode.update(0.0, &r, running()), State::kCheckHome);
  EXPECT_EQ(mode.confirm_home(0.0, false), State::kPosition);
  EXPECT_EQ(mode.refusal(), Refusal::kNotAtHome);
  EXPECT_EQ(mode.session(), 3u);
  EXPECT_EQ(mode.update(0.02, &r, running()), State::kPosition);  // no second home check
  EXPECT_EQ(mode.refusal(), Refusal::kNotAtHome);
  enter(4, 0.04);
  EXPECT_EQ(mode.refusal(), Refusal::kNone);
}

TEST_F(CalibrationTorqueModeTest, EntryNeedsRunningDrivesMotorsAtRestAndTorquesInRange) {
  CalibrationCycleState stopped = running();
  stopped.drives_run = false;
  auto r = request(1, 1.0);
  EXPECT_EQ(mode.update(0.0, &r, stopped), State::kPosition);
  EXPECT_EQ(mode.refusal(), Refusal::kSafety);

  CalibrationCycleState turning = running();
  turning.motor_speeds(5) = -1.0;  // [rad/s] > 0.67 rad/s (1 mm/s of cable)
  r.session = 2;
  EXPECT_EQ(mode.update(0.0, &r, turning), State::kPosition);
  EXPECT_EQ(mode.refusal(), Refusal::kMoving);

  CalibrationCycleState moving = running();
  moving.setpoint_moving = true;
  r.session = 3;
  EXPECT_EQ(mode.update(0.0, &r, moving), State::kPosition);
  EXPECT_EQ(mode.refusal(), Refusal::kMoving);

  for (const double tau : {-0.1, 4.1}) {  // winding out, or over the limit
    auto bad = request(static_cast<std::uint32_t>(10 + tau * 10), 1.0);
    bad.tau(2) = tau;
    EXPECT_EQ(mode.update(0.0, &bad, running()), State::kPosition) << tau;
    EXPECT_EQ(mode.refusal(), Refusal::kTorqueLimit) << tau;
  }
}

TEST_F(CalibrationTorqueModeTest, TorqueModeEndsOnSafetyMotionSpeedBadTorqueAndOnRequest) {
  std::uint32_t session = 20;
  const auto expect_end = [&](const CalibrationTorqueRequest* r, const CalibrationCycleState& s, Refusal why) {
    enter(++session, 1.0);
    EXPECT_EQ(mode.update(1.01, r, s), State::kPosition) << static_cast<int>(why);
    EXPECT_TRUE(mode.left_torque_mode());
    EXPECT_EQ(mode.refusal(), why);
    EXPECT_DOUBLE_EQ(mode.torque().norm(), 0.0);
  };
  CalibrationCycleState s = running();
  s.drives_run = false;
  expect_end(nullptr, s, Refusal::kSafety);
  s = running();
  s.setpoint_moving = true;
  expect_end(nullptr, s, Refusal::kMotionStarted);
  s = running();
  s.motor_speeds(0) = mode.limits().guard_motor_speed + 0.1;  // [rad/s] (ROMP: 6.7 rad/s = 0.01 m/s)
  expect_end(nullptr, s, Refusal::kMotorSpeed);
  auto too_much = request(session + 1, 5.0);
  enter(session + 1, 1.0);
  EXPECT_EQ(mode.update(1.01, &too_much, running()), State::kPosition);
  EXPECT_EQ(mode.refusal(), Refusal::kTorqueLimit);
  session += 1;
  auto done = request(session + 1, 0.0, false);
  expect_end(&done, running(), Refusal::kNone);
  // A finished session does not start again.
  auto again = request(session, 1.0);
  EXPECT_EQ(mode.update(1.02, &again, running()), State::kPosition);
}

TEST_F(CalibrationTorqueModeTest, ANewSessionEndsTheTorqueModeOfThePreviousOne) {
  enter(1, 0.0);
  const auto other = request(2, 1.0);
  EXPECT_EQ(mode.update(0.02, &other, running()), State::kCheckHome);
  EXPECT_TRUE(mode.left_torque_mode());
  EXPECT_EQ(mode.confirm_home(0.02, true), State::kTorque);
  EXPECT_EQ(mode.session(), 2u);
}

}  // namespace
}  // namespace cdpr
