// The stop state machine: causes, categories from the cell files, escalation, reset, clock.
#include "cdpr/safety/safety_state_machine.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <numbers>
#include <string>

#include "safety_harness.hpp"

namespace cdpr {
namespace {

using test::SafetyHarness;
using test::cell_category;

// ---------------------------------------------------------------------------------------------
// Every cause triggers with the category of the cell file, on both reference cells.

struct CauseCase {
  const char* name;
  SafetyCauseCode code;
  const char* cell_code;  // category expected from this rule ("" = operator stop)
  std::function<void(SafetyHarness&)> inject;
  bool romp_only = false;
};

std::vector<CauseCase> cause_cases() {
  return {
      {"operator_estop", SafetyCauseCode::kEmergencyStop, "",
       [](SafetyHarness& h) { h.in.requests.emergency_stop = EmergencyStopRequest{SafetyStopCategory::kNone, OperatorName("alice")}; }},
      {"service_lost_estimation", SafetyCauseCode::kServiceLost, "service_lost",
       [](SafetyHarness& h) { h.in.services[static_cast<std::size_t>(SafetyService::kEstimation)].alive = false; }},
      {"deadline_payload_estimate", SafetyCauseCode::kDeadlineMissed, "service_lost",
       [](SafetyHarness& h) {
         h.muted[static_cast<std::size_t>(SafetyTopic::kPayloadEstimate)] = true;
         h.steps(60);  // 120 ms > 100 ms
       }},
      {"over_tension", SafetyCauseCode::kTensionHigh, "over_tension",
       [](SafetyHarness& h) { h.in.tensions->t(2) = 1.05 * h.cell.tension.trip; }},
      {"slack", SafetyCauseCode::kTensionLow, "slack_cable",
       [](SafetyHarness& h) {  // a slow decrease (a sudden one is a cable failure)
         const double t0 = h.in.tensions->t(4);
         for (int k = 0; k <= 1000; ++k) {
           h.in.tensions->t(4) = 0.5 * h.cell.tension.slack_alarm +
                                 (t0 - 0.5 * h.cell.tension.slack_alarm) * (1.0 - k / 1000.0);
           if (k < 1000) { (void)h.step(); }
         }
       }},
      {"cable_failure", SafetyCauseCode::kCableFailure, "cable_failure",
       [](SafetyHarness& h) { h.in.tensions->t(1) = 0.0; }},
      {"workspace_setpoint", SafetyCauseCode::kWorkspace, "workspace_limit",
       [](SafetyHarness& h) { h.in.setpoint->pose.position.z() = h.cell.workspace.max.z() + 0.01; }},
      {"workspace_estimate", SafetyCauseCode::kWorkspace, "workspace_limit",
       [](SafetyHarness& h) { h.in.pose_estimate->pose.position.x() = h.cell.workspace.min.x() - 0.01; }},
      {"speed_setpoint", SafetyCauseCode::kSpeed, "speed_limit",
       [](SafetyHarness& h) { h.in.setpoint->twist(1) = 1.1 * h.cell.stop.safely_limited_speed; }},
      {"payload_limit", SafetyCauseCode::kPayload, "payload_limit",
       [](SafetyHarness& h) { h.in.payload->mass = h.cell.payload_limit + 10.0; }},
      {"tda_infeasible", SafetyCauseCode::kTdaInfeasible, "tda_infeasible",
       [](SafetyHarness& h) { h.in.tda_feasible = false; }},
      {"drive_fault", SafetyCauseCode::kDriveFault, "drive_fault",
       [](SafetyHarness& h) { h.in.drives.fault_bits[5] = 0x1; }},
      {"pose_estimate_invalid", SafetyCauseCode::kPoseEstimate, "pose_estimate",
       [](SafetyHarness& h) {
         h.in.pose_estimate->valid = false;
         h.steps(55);  // 110 ms > 100 ms
       }},
      {"sensor_fault", SafetyCauseCode::kSensorFault, "sensor_fault",
       [](SafetyHarness& h) { h.in.tensions->status[3] = TensionStatus::kFault; }, true},
      {"magnet_capacity", SafetyCauseCode::kPayload, "payload_limit",
       [](SafetyHarness& h) {
         h.in.magnet_on[0] = true;  // one magnet: 147 kg
         h.in.payload->payload_mass = 249.0;
         h.in.payload->mass = h.cell.platform.mass + 249.0;
       }, true},
  };
}

class CauseCategory : public ::testing::TestWithParam<const char*> {};

TEST_P(CauseCategory, EachCauseStopsWithTheCellsCategory) {
  const std::string cell_name = GetParam();
  for (const CauseCase& cc : cause_cases()) {
    if (cc.romp_only && cell_name != "romp") {
      continue;
    }
    SCOPED_TRACE(cc.name);
    SafetyHarness h(cell_name);
    h.start();
    cc.inject(h);
    (void)h.step();
    const SafetyCause* cause = h.find(cc.code);
    ASSERT_NE(cause, nullptr);
    const SafetyStopCategory expected = std::string(cc.cell_code).empty()
                                            ? to_safety_category(h.cell.stop.operator_stop)
                                            : cell_category(h.cell, cc.cell_code);
    EXPECT_EQ(cause->category, expected) << describe(*cause);
    EXPECT_TRUE(cause->active);
    EXPECT_EQ(h.out.stop_category, expected);
    EXPECT_TRUE(h.out.latched);
    EXPECT_FALSE(h.out.reset_allowed);
    if (expected == SafetyStopCategory::kSto) {
      EXPECT_EQ(h.out.state, SafetyStateKind::kStopped);
      EXPECT_EQ(h.out.drive_action, DriveAction::kStoBrake);
    } else {
      EXPECT_EQ(h.out.state, SafetyStateKind::kStopping);  // the platform is moving
      EXPECT_EQ(h.out.drive_action, DriveAction::kSs1Decelerate);
    }
    EXPECT_FALSE(describe(*cause).empty());
  }
}

INSTANTIATE_TEST_SUITE_P(ReferenceCells, CauseCategory, ::testing::Values("romp", "rowc"));

TEST(SafetyStateMachine, CellFilesGiveTheExpectedCategories) {
  // Independent of the table code: what the cell files say today (deploy/cells/*.textproto).
  for (const char* name : {"romp", "rowc"}) {
    const StopCategoryTable table(test::cell(name));
    EXPECT_EQ(table.category(SafetyCauseCode::kTensionHigh), SafetyStopCategory::kSto);
    EXPECT_EQ(table.category(SafetyCauseCode::kCableFailure), SafetyStopCategory::kSto);
    EXPECT_EQ(table.category(SafetyCauseCode::kTensionLow), SafetyStopCategory::kSs1);
    EXPECT_EQ(table.category(SafetyCauseCode::kWorkspace), SafetyStopCategory::kSs1);
    // ROWC: an overwhelming force is braked at once (the drives hold their torque until the brakes do).
    EXPECT_EQ(table.category(SafetyCauseCode::kTdaInfeasible),
              std::string(name) == "rowc" ? SafetyStopCategory::kSto : SafetyStopCategory::kSs1);
    EXPECT_EQ(table.category(SafetyCauseCode::kSensorFault), SafetyStopCategory::kSto);  // default
    EXPECT_EQ(table.operator_stop(), SafetyStopCategory::kSs1);
    EXPECT_EQ(table.service_lost(SafetyService::kGateway), SafetyStopCategory::kSto);
    EXPECT_EQ(table.deadline(SafetyTopic::kTeleopCommand), SafetyStopCategory::kSto);
  }
}

TEST(SafetyStateMachine, EmergencyStopWithRequestedStoCategory) {
  SafetyHarness h("romp");
  h.start();
  h.in.requests.emergency_stop = EmergencyStopRequest{SafetyStopCategory::kSto, OperatorName("bob")};
  (void)h.step();
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopped);
  EXPECT_EQ(h.out.stop_category, SafetyStopCategory::kSto);
  const SafetyCause* c = h.find(SafetyCauseCode::kEmergencyStop);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->operator_name.view(), "bob");
  EXPECT_EQ(describe(*c), "Operator e-stop pressed by bob");
}

// ---------------------------------------------------------------------------------------------
// Priority and escalation.

TEST(SafetyStateMachine, MostSevereCategoryWinsInTheSameCycle) {
  SafetyHarness h("romp");
  h.start();
  h.in.tda_feasible = false;                              // SS1
  h.in.tensions->t(0) = h.cell.tension.trip + 100.0;      // STO
  (void)h.step();
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopped);
  EXPECT_EQ(h.out.stop_category, SafetyStopCategory::kSto);
  EXPECT_EQ(h.out.cause_count, 2u);
}

TEST(SafetyStateMachine, Ss1EscalatesToStoWhenAStoCauseArrives) {
  SafetyHarness h("romp");
  h.start();
  h.in.requests.emergency_stop = EmergencyStopRequest{SafetyStopCategory::kNone, OperatorName("alice")};
  (void)h.step();
  ASSERT_EQ(h.out.state, SafetyStateKind::kStopping);
  h.steps(50);  // 100 ms into the SS1, still moving
  ASSERT_EQ(h.out.state, SafetyStateKind::kStopping);
  EXPECT_EQ(h.out.stop_category, SafetyStopCategory::kSs1);
  h.in.drives.fault_bits[2] = 0x40;
  (void)h.step();
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopped);
  EXPECT_EQ(h.out.stop_category, SafetyStopCategory::kSto);
  EXPECT_EQ(h.out.drive_action, DriveAction::kStoBrake);
  EXPECT_TRUE(h.out.escalated);
}

TEST(SafetyStateMachine, Ss1EscalatesToStoWhenTheWindowElapsesWithoutRest) {
  SafetyHarness h("romp");  // fixed window 0.5 s + margin 0.1 s = 300 cycles at 500 Hz
  h.start();
  h.in.tda_feasible = false;
  (void)h.step();
  ASSERT_EQ(h.out.state, SafetyStateKind::kStopping);
  const std::int64_t started = h.out.stop_started_ns;
  EXPECT_EQ(started, h.in.stamp_ns);
  EXPECT_DOUBLE_EQ(h.out.stop_time_limit, 0.6);
  h.steps(299);  // 598 ms
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopping);
  h.steps(2);    // 602 ms
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopped);
  EXPECT_EQ(h.out.stop_category, SafetyStopCategory::kSto);
  EXPECT_TRUE(h.out.escalated);
  const SafetyCause* c = h.find(SafetyCauseCode::kOther);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->other, OtherReason::kStopTimeout);
  EXPECT_EQ(describe(*c), "The controlled stop did not reach rest within 600 ms: torque off and brakes applied");
}

TEST(SafetyStateMachine, Ss1EndsStoppedWhenThePlatformComesToRest) {
  SafetyHarness h("rowc");
  h.start();
  h.in.setpoint->pose.position.y() = h.cell.workspace.max.y() + 0.02;
  (void)h.step();
  ASSERT_EQ(h.out.state, SafetyStateKind::kStopping);
  h.steps(100);
  h.stop_moving();
  (void)h.step();
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopping);  // rest must hold for rest_hold (20 ms)
  h.steps(10);
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopped);
  EXPECT_EQ(h.out.stop_category, SafetyStopCategory::kSs1);
  EXPECT_EQ(h.out.drive_action, DriveAction::kStoBrake);
  EXPECT_FALSE(h.out.escalated);
  EXPECT_EQ(h.count(SafetyCauseCode::kOther), 0);
}

TEST(SafetyStateMachine, TimeOptimalProfileWindowCoversAStopFromTheSafelyLimitedSpeed) {
  const CellModel& rowc = test::cell("rowc");  // time-optimal, j 5, a 2, SLS 1.1
  const SafetyOptions o = SafetyOptions::from_cell(rowc);
  // v0 = 1.1 + 4/10 = 1.5 m/s >= a^2/j = 0.8: T = 1.5/2 + 2/5 = 1.15 s, + a/j = 1.55 s.
  EXPECT_NEAR(o.ss1_window, 1.55, 1e-12);
  EXPECT_NEAR(SafetyOptions::from_cell(test::cell("romp")).ss1_window, 0.5, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Reset.

TEST(SafetyStateMachine, ResetRefusedWhileAConditionPersistsAcceptedAfterItClears) {
  SafetyHarness h("romp");
  h.start();
  h.stop_moving();
  h.in.tensions->t(2) = 5120.0;
  (void)h.step();
  ASSERT_EQ(h.out.state, SafetyStateKind::kStopped);
  const std::uint64_t raised_cycle = h.out.causes[0].cycle;

  h.in.requests.reset = ResetRequest{OperatorName("carol")};
  (void)h.step();
  EXPECT_EQ(h.out.reset_result, ResetResult::kRefusedCauseActive);
  EXPECT_EQ(h.out.reset_blocking_cause, 0);
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopped);
  std::array<char, 256> text{};
  describe_reset(h.out, text);
  EXPECT_STREQ(text.data(),
               "Reset refused: still present: Cable 3 tension 5120 N is above the trip limit 5000 N");

  // The condition clears: still listed (latched), inactive, reset now allowed.
  h.in.tensions->t(2) = 900.0;
  (void)h.step();
  ASSERT_EQ(h.out.cause_count, 1u);
  EXPECT_FALSE(h.out.causes[0].active);
  EXPECT_EQ(h.out.causes[0].cycle, raised_cycle);
  EXPECT_EQ(h.out.causes[0].cleared_cycle, h.in.cycle);
  EXPECT_TRUE(h.out.latched);
  EXPECT_TRUE(h.out.reset_allowed);
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopped);
  h.steps(20);
  EXPECT_EQ(h.out.cause_count, 1u);  // stays listed until the reset

  // Without an operator: refused.
  h.in.requests.reset = ResetRequest{};
  (void)h.step();
  EXPECT_EQ(h.out.reset_result, ResetResult::kRefusedNoOperator);
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopped);

  h.in.requests.reset = ResetRequest{OperatorName("carol")};
  (void)h.step();
  EXPECT_EQ(h.out.reset_result, ResetResult::kAccepted);
  EXPECT_EQ(h.out.state, SafetyStateKind::kNormal);
  EXPECT_EQ(h.out.drive_action, DriveAction::kRun);
  EXPECT_EQ(h.out.stop_category, SafetyStopCategory::kNone);
  EXPECT_EQ(h.out.cause_count, 0u);
  EXPECT_FALSE(h.out.latched);
  EXPECT_EQ(h.out.last_reset_by.view(), "carol");
  EXPECT_EQ(h.out.last_reset_cycle, h.in.cycle);
  EXPECT_EQ(h.out.last_reset_stamp_ns, h.in.stamp_ns);
}

TEST(SafetyStateMachine, ResetRefusedDuringTheControlledStop) {
  SafetyHarness h("romp");
  h.start();
  h.in.requests.emergency_stop = EmergencyStopRequest{SafetyStopCategory::kNone, OperatorName("alice")};
  (void)h.step();
  (void)h.step();  // the e-stop request is an event: its condition clears at once
  ASSERT_EQ(h.out.state, SafetyStateKind::kStopping);
  EXPECT_FALSE(h.out.causes[0].active);
  EXPECT_FALSE(h.out.reset_allowed);
  h.in.requests.reset = ResetRequest{OperatorName("alice")};
  (void)h.step();
  EXPECT_EQ(h.out.reset_result, ResetResult::kRefusedStopInProgress);
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopping);
}

TEST(SafetyStateMachine, ResetWithNothingListedIsANoOp) {
  SafetyHarness h("romp");
  h.start();
  h.in.requests.reset = ResetRequest{OperatorName("dave")};
  (void)h.step();
  EXPECT_EQ(h.out.reset_result, ResetResult::kNothingToReset);
  EXPECT_EQ(h.out.state, SafetyStateKind::kNormal);
  EXPECT_EQ(h.out.last_reset_by.view(), "alice");  // from start()
}

TEST(SafetyStateMachine, LatchedCausesStayListedAndReoccurrencesAreCounted) {
  SafetyHarness h("romp");
  h.start();
  h.stop_moving();
  h.in.tda_feasible = false;
  (void)h.step();
  h.in.tda_feasible = true;
  (void)h.step();
  ASSERT_FALSE(h.out.causes[0].active);
  h.in.tda_feasible = false;
  (void)h.step();
  EXPECT_TRUE(h.out.causes[0].active);
  EXPECT_EQ(h.out.causes[0].occurrences, 2u);
  EXPECT_EQ(h.out.cause_count, 1u);
  // Absent input (no ControlStatus this update): the condition keeps its state.
  h.in.tda_feasible.reset();
  (void)h.step();
  EXPECT_TRUE(h.out.causes[0].active);
}

TEST(SafetyStateMachine, AcknowledgeMarksCausesWithoutChangingTheState) {
  SafetyHarness h("romp");
  h.start();
  h.in.drives.fault_bits[0] = 0x4;
  (void)h.step();
  h.in.requests.acknowledge = OperatorName("erin");
  (void)h.step();
  EXPECT_TRUE(h.out.causes[0].acknowledged);
  EXPECT_EQ(h.out.last_acknowledge_by.view(), "erin");
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopped);
  EXPECT_EQ(h.out.cause_count, 1u);
}

TEST(SafetyStateMachine, StartsStoppedWithTheRestartInterlock) {
  SafetyHarness h("rowc");
  (void)h.update();
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopped);
  EXPECT_EQ(h.out.drive_action, DriveAction::kStoBrake);
  ASSERT_EQ(h.out.cause_count, 1u);
  EXPECT_EQ(describe(h.out.causes[0]), "Safety supervision started: a reset is required before motion");
  (void)h.step();
  EXPECT_TRUE(h.out.reset_allowed);
}

// ---------------------------------------------------------------------------------------------
// Tensions: slack only while powered; cable failure versus slow decrease versus slack.

TEST(SafetyStateMachine, SlackIsNotAnAlarmOnTheBrakes) {
  SafetyHarness h("romp");
  h.start();
  h.stop_moving();
  h.in.drives.brake_engaged.fill(true);
  h.in.drives.enabled.fill(false);
  h.in.drives.sto = true;
  for (int k = 0; k < 200; ++k) {  // tension relaxes slowly to 0 on the brakes (platform set down)
    h.in.tensions->t(3) = std::max(0.0, h.cell.calibration_tensions(3) * (1.0 - k / 150.0));
    (void)h.step();
  }
  EXPECT_EQ(h.count(SafetyCauseCode::kTensionLow), 0);
  EXPECT_EQ(h.count(SafetyCauseCode::kCableFailure), 0);
  // Powered again: the slack alarm arms after slack_arming_delay (0.5 s = 250 cycles).
  h.in.drives.brake_engaged.fill(false);
  h.in.drives.enabled.fill(true);
  h.in.drives.sto = false;
  h.steps(240);
  EXPECT_EQ(h.count(SafetyCauseCode::kTensionLow), 0);
  h.steps(20);
  const SafetyCause* c = h.find(SafetyCauseCode::kTensionLow);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->cable, 3);
  EXPECT_EQ(describe(*c), "Cable 4 tension 0 N is below the slack limit 25 N");
}

TEST(SafetyStateMachine, SuddenLossIsACableFailureNotASlackAlarm) {
  SafetyHarness h("romp");
  h.start();
  h.in.tensions->t(6) = 438.0;
  (void)h.step();
  h.in.tensions->t(6) = 3.0;  // within one cycle (2 ms)
  (void)h.step();
  EXPECT_EQ(h.count(SafetyCauseCode::kTensionLow), 0);
  const SafetyCause* c = h.find(SafetyCauseCode::kCableFailure);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->cable, 6);
  EXPECT_EQ(c->category, SafetyStopCategory::kSto);
  EXPECT_EQ(describe(*c),
            "Cable 7 lost its tension suddenly (438 N to 3 N within 20 ms): possible cable failure");
  h.steps(100);
  EXPECT_TRUE(h.find(SafetyCauseCode::kCableFailure)->active);  // still without tension
  EXPECT_EQ(h.count(SafetyCauseCode::kTensionLow), 0);
  h.in.requests.reset = ResetRequest{OperatorName("alice")};
  (void)h.step();
  EXPECT_EQ(h.out.reset_result, ResetResult::kRefusedCauseActive);
  h.in.tensions->t(6) = 400.0;  // cable replaced and re-tensioned
  (void)h.step();
  EXPECT_FALSE(h.find(SafetyCauseCode::kCableFailure)->active);
}

TEST(SafetyStateMachine, SlowDecreaseIsASlackAlarmNotACableFailure) {
  SafetyHarness h("romp");
  h.start();
  const double t0 = h.cell.calibration_tensions(1);
  for (int k = 0; k <= 1000; ++k) {  // to zero over 2 s, while powered
    h.in.tensions->t(1) = t0 * (1.0 - k / 1000.0);
    (void)h.step();
  }
  EXPECT_EQ(h.count(SafetyCauseCode::kCableFailure), 0);
  const SafetyCause* c = h.find(SafetyCauseCode::kTensionLow);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->cable, 1);
  EXPECT_EQ(c->category, test::cell_category(h.cell, "slack_cable"));
}

TEST(SafetyStateMachine, OutOfRangeSensorAtTheTripLimitIsOverTension) {
  SafetyHarness h("romp");
  h.start();
  h.in.tensions->t(0) = h.cell.tension.trip;  // clamped at the calibrated span
  h.in.tensions->status[0] = TensionStatus::kOutOfRange;
  (void)h.step();
  EXPECT_NE(h.find(SafetyCauseCode::kTensionHigh), nullptr);
}

// ---------------------------------------------------------------------------------------------
// Deadlines per topic, liveliness.

TEST(SafetyStateMachine, DeadlineCausePerTopic) {
  for (const SafetyTopic topic :
       {SafetyTopic::kDriveCommand, SafetyTopic::kPlatformSetpoint, SafetyTopic::kCableTension,
        SafetyTopic::kPayloadEstimate, SafetyTopic::kPoseEstimate, SafetyTopic::kControlStatus}) {
    SCOPED_TRACE(to_string(topic));
    SafetyHarness h("romp");
    h.start();
    const auto i = static_cast<std::size_t>(topic);
    h.muted[i] = true;
    const double deadline = h.machine.options().topic_deadline[i];
    const int cycles = static_cast<int>(std::lround(deadline * h.cell.control.rate));
    h.steps(cycles);  // age == deadline: not yet
    EXPECT_EQ(h.count(SafetyCauseCode::kDeadlineMissed), 0);
    (void)h.step();
    ASSERT_EQ(h.count(SafetyCauseCode::kDeadlineMissed), 1);
    EXPECT_EQ(h.find(SafetyCauseCode::kDeadlineMissed)->topic, topic);
    // The topic comes back: the condition clears, the cause stays listed.
    h.muted[i] = false;
    (void)h.step();
    EXPECT_FALSE(h.find(SafetyCauseCode::kDeadlineMissed)->active);
  }
}

TEST(SafetyStateMachine, DriveCommandDeadlineText) {
  SafetyHarness h("romp");  // 500 Hz: deadline 5 cycles = 10 ms
  h.start();
  h.muted[static_cast<std::size_t>(SafetyTopic::kDriveCommand)] = true;
  h.steps(6);  // 12 ms
  const SafetyCause* c = h.find(SafetyCauseCode::kDeadlineMissed);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(describe(*c), "The control service stopped responding (no DriveCommand for 12 ms)");
  EXPECT_EQ(c->category, SafetyStopCategory::kSto);  // floor: no SS1 without control
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopped);
}

TEST(SafetyStateMachine, DriveStateDeadlineComesFromTheMiddleware) {
  SafetyHarness h("rowc");
  h.start();
  // No new DriveState: the wrapper re-runs the update at the last cycle with the event flag.
  h.in.topics[static_cast<std::size_t>(SafetyTopic::kDriveState)].deadline_missed = true;
  (void)h.update();
  const SafetyCause* c = h.find(SafetyCauseCode::kDeadlineMissed);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->topic, SafetyTopic::kDriveState);
  EXPECT_EQ(describe(*c), "The drives stopped responding (DriveState missed its 10 ms deadline)");
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopped);
}

TEST(SafetyStateMachine, TeleopDeadlineOnlyWhileTeleopIsActive) {
  SafetyHarness h("romp");
  h.start();
  const auto i = static_cast<std::size_t>(SafetyTopic::kTeleopCommand);
  h.muted[i] = true;
  h.in.topics[i].last_seen_ns = kNeverSeen;
  h.steps(500);  // 1 s, teleop off
  EXPECT_EQ(h.count(SafetyCauseCode::kDeadlineMissed), 0);
  h.in.teleop_active = true;  // the lease starts at the next update: 200 ms to get a command
  h.steps(101);
  EXPECT_EQ(h.count(SafetyCauseCode::kDeadlineMissed), 0);
  h.steps(1);
  const SafetyCause* c = h.find(SafetyCauseCode::kDeadlineMissed);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->topic, SafetyTopic::kTeleopCommand);
  EXPECT_EQ(describe(*c), "The teleoperation joystick stopped responding (no TeleopCommand for 202 ms)");
  // Teleop switched off: the condition is gone.
  h.in.teleop_active = false;
  (void)h.step();
  EXPECT_FALSE(h.find(SafetyCauseCode::kDeadlineMissed)->active);
}

TEST(SafetyStateMachine, TeleopDeadlineCategoryFollowsAPerTopicRule) {
  CellModel cell = test::cell("romp");
  cell.stop.categories.emplace_back("deadline_missed.teleop_command", StopCategory::kSs1);
  SafetyHarness h(cell, SafetyOptions::from_cell(cell));
  h.start();
  const auto i = static_cast<std::size_t>(SafetyTopic::kTeleopCommand);
  h.in.teleop_active = true;
  h.muted[i] = true;
  h.steps(102);
  ASSERT_NE(h.find(SafetyCauseCode::kDeadlineMissed), nullptr);
  EXPECT_EQ(h.find(SafetyCauseCode::kDeadlineMissed)->category, SafetyStopCategory::kSs1);
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopping);
}

TEST(SafetyStateMachine, ServiceLostAndServiceFaultTexts) {
  SafetyHarness h("romp");
  h.start();
  h.in.services[static_cast<std::size_t>(SafetyService::kEstimation)].alive = false;
  h.in.services[static_cast<std::size_t>(SafetyService::kTrajectory)].fault = true;
  (void)h.step();
  ASSERT_EQ(h.count(SafetyCauseCode::kServiceLost), 2);
  EXPECT_EQ(describe(h.out.causes[0]), "The trajectory service reports a fault");
  EXPECT_EQ(describe(h.out.causes[1]), "The estimation service stopped responding (liveliness lost)");
}

TEST(SafetyStateMachine, NeverSeenTopicsAndServicesAreToleratedDuringTheStartupGrace) {
  SafetyHarness h("romp");  // startup grace 5 s
  const auto i = static_cast<std::size_t>(SafetyTopic::kPayloadEstimate);
  h.muted[i] = true;
  h.in.topics[i].last_seen_ns = kNeverSeen;
  h.in.services[static_cast<std::size_t>(SafetyService::kGateway)].alive = false;
  (void)h.update();
  h.steps(2499);  // 4.998 s
  EXPECT_EQ(h.count(SafetyCauseCode::kDeadlineMissed), 0);
  EXPECT_EQ(h.count(SafetyCauseCode::kServiceLost), 0);
  h.steps(2);
  EXPECT_EQ(h.count(SafetyCauseCode::kDeadlineMissed), 1);
  EXPECT_EQ(h.count(SafetyCauseCode::kServiceLost), 1);
}

// ---------------------------------------------------------------------------------------------
// Motion and payload.

TEST(SafetyStateMachine, EstimatedSpeedFromSuccessivePoses) {
  SafetyHarness h("romp");
  h.start();
  const double v = 1.3;  // [m/s] > 1.2 m/s safely limited speed
  for (int k = 0; k < 30; ++k) {
    h.in.pose_estimate->pose.position.y() += v / h.cell.control.rate;
    (void)h.step();
  }
  const SafetyCause* c = h.find(SafetyCauseCode::kSpeed);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->source, MotionSource::kPoseEstimate);
  EXPECT_NEAR(c->value, v, 1e-6);
  EXPECT_EQ(describe(*c), "Platform speed 1.30 m/s (measured) is above the safely limited speed 1.20 m/s");
  EXPECT_EQ(h.count(SafetyCauseCode::kSpeed), 1);
}

TEST(SafetyStateMachine, SpeedJustBelowTheLimitIsNoCause) {
  SafetyHarness h("rowc");
  h.start();
  for (int k = 0; k < 100; ++k) {
    h.in.pose_estimate->pose.position.x() += 1.09 / h.cell.control.rate;
    h.in.setpoint->twist(0) = 1.09;
    h.in.setpoint->twist(5) = 0.99 * h.machine.options().safely_limited_angular_speed;
    (void)h.step();
  }
  EXPECT_EQ(h.out.state, SafetyStateKind::kNormal);
}

TEST(SafetyStateMachine, AngularSpeedOfTheSetpoint) {
  SafetyHarness h("romp");
  h.start();
  h.in.setpoint->twist(5) = 40.0 * std::numbers::pi / 180.0;  // limit 1.2 * 30 deg/s = 36 deg/s
  (void)h.step();
  const SafetyCause* c = h.find(SafetyCauseCode::kSpeed);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->axis, 1);
  EXPECT_EQ(describe(*c), "Platform rotation speed 40 deg/s (setpoint) is above the limit 36 deg/s");
}

TEST(SafetyStateMachine, WorkspaceAndPayloadTexts) {
  SafetyHarness h("romp");
  h.start();
  h.in.setpoint->pose.position.z() = 2.5;
  h.in.payload->mass = 850.0;
  (void)h.step();
  const SafetyCause* w = h.find(SafetyCauseCode::kWorkspace);
  const SafetyCause* p = h.find(SafetyCauseCode::kPayload);
  ASSERT_NE(w, nullptr);
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(describe(*w), "Platform z = 2.500 m (setpoint) is outside the workspace: above the maximum 2.400 m");
  EXPECT_EQ(describe(*p), "Payload 850 kg is above the payload limit 800 kg");
}

TEST(SafetyStateMachine, MagnetCapacityCountsOnlyEnergizedMagnets) {
  SafetyHarness h("romp");
  h.start();
  h.in.payload->payload_mass = 249.0;  // plate M2
  h.in.payload->mass = h.cell.platform.mass + 249.0;
  h.in.magnet_on = {true, true, false, false, false};  // 2 x 147 kg = 294 kg: holds
  h.steps(5);
  EXPECT_EQ(h.out.state, SafetyStateKind::kNormal);
  h.in.magnet_on = {true, false, false, false, false};  // 147 kg: does not hold
  (void)h.step();
  const SafetyCause* c = h.find(SafetyCauseCode::kPayload);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->payload_check, PayloadCheck::kMagnetCapacity);
  EXPECT_EQ(describe(*c),
            "Carried load 249 kg is above the holding capacity 147 kg of the 1 energized magnet");
}

TEST(SafetyStateMachine, InvalidPayloadEstimateIsNotChecked) {
  SafetyHarness h("romp");
  h.start();
  h.in.payload->mass = 2000.0;
  h.in.payload->valid = false;
  h.steps(10);
  EXPECT_EQ(h.out.state, SafetyStateKind::kNormal);
}

TEST(SafetyStateMachine, DriveFaultText) {
  SafetyHarness h("romp");
  h.start();
  h.in.drives.fault_bits[2] = 0x1 | 0x4;
  (void)h.step();
  ASSERT_NE(h.find(SafetyCauseCode::kDriveFault), nullptr);
  EXPECT_EQ(describe(*h.find(SafetyCauseCode::kDriveFault)), "Drive 3 reports a fault: overcurrent, encoder");
}

// ---------------------------------------------------------------------------------------------
// The one clock, FAULT.

TEST(SafetyStateMachine, TimestampsComeFromTheInputCycleAndStamp) {
  SafetyHarness h("romp");
  h.start();
  h.steps(17);
  h.in.tensions->t(5) = 6000.0;
  (void)h.step();
  const std::uint64_t cycle = h.in.cycle;
  const std::int64_t stamp = h.in.stamp_ns;
  EXPECT_EQ(cycle, SafetyHarness::kCycle0 + 2 + 252 + 17 + 1);
  EXPECT_EQ(h.out.cycle, cycle);
  EXPECT_EQ(h.out.stamp_ns, stamp);
  const SafetyCause* c = h.find(SafetyCauseCode::kTensionHigh);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->cycle, cycle);
  EXPECT_EQ(c->stamp_ns, stamp);
  EXPECT_EQ(h.out.stop_started_ns, stamp);
  const std::uint64_t seq = h.out.seq;
  h.steps(3);
  EXPECT_EQ(h.out.seq, seq + 3);
  EXPECT_EQ(h.find(SafetyCauseCode::kTensionHigh)->cycle, cycle);  // raise time is kept
}

TEST(SafetyStateMachine, NonFiniteInputIsAFaultNeedingAReset) {
  SafetyHarness h("romp");
  h.start();
  h.in.tensions->t(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(h.step(), SafetyUpdateStatus::kInputRejected);
  EXPECT_EQ(h.out.state, SafetyStateKind::kFault);
  EXPECT_EQ(h.out.drive_action, DriveAction::kStoBrake);
  const SafetyCause* c = h.find(SafetyCauseCode::kOther);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(describe(*c), "Safety input invalid: tension of cable 3 is not a number");
  EXPECT_EQ(h.count(SafetyCauseCode::kTensionHigh), 0);
  h.in.requests.reset = ResetRequest{OperatorName("alice")};
  (void)h.step();
  EXPECT_EQ(h.out.reset_result, ResetResult::kRefusedCauseActive);
  h.in.tensions->t(2) = 500.0;
  EXPECT_EQ(h.step(), SafetyUpdateStatus::kOk);
  EXPECT_EQ(h.out.state, SafetyStateKind::kFault);  // latched
  h.in.requests.reset = ResetRequest{OperatorName("alice")};
  (void)h.step();
  EXPECT_EQ(h.out.reset_result, ResetResult::kAccepted);
  EXPECT_EQ(h.out.state, SafetyStateKind::kNormal);
}

TEST(SafetyStateMachine, ClockGoingBackwardsIsAFault) {
  SafetyHarness h("rowc");
  h.start();
  h.in.stamp_ns -= 10 * h.period_ns;
  h.in.cycle -= 10;
  EXPECT_EQ(h.update(), SafetyUpdateStatus::kInputRejected);
  EXPECT_EQ(h.out.state, SafetyStateKind::kFault);
  ASSERT_NE(h.find(SafetyCauseCode::kOther), nullptr);
  EXPECT_EQ(h.find(SafetyCauseCode::kOther)->other, OtherReason::kClockBackwards);
}

TEST(SafetyStateMachine, FullCauseListEndsInStoWithAnOverflowEntry) {
  SafetyHarness h("romp");
  h.start();
  for (std::size_t k = 0; k < kCableCount; ++k) {
    h.in.drives.fault_bits[k] = 0x2;                 // 8 drive faults
    h.in.tensions->status[k] = TensionStatus::kFault;  // 8 sensor faults
  }
  h.in.setpoint->pose.position.z() = 10.0;
  h.in.setpoint->twist.setConstant(5.0);
  h.in.pose_estimate->valid = false;
  for (std::size_t i = 0; i < kSafetyServiceCount; ++i) {
    h.in.services[i].alive = false;
  }
  h.muted.fill(true);
  h.in.teleop_active = true;
  h.in.tda_feasible = false;
  h.in.payload->mass = 5000.0;
  h.steps(300);
  EXPECT_EQ(h.out.cause_count, kMaxSafetyCauses);
  EXPECT_EQ(h.out.causes[kMaxSafetyCauses - 1].other, OtherReason::kCauseListFull);
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopped);
  EXPECT_EQ(h.out.stop_category, SafetyStopCategory::kSto);
}

TEST(SafetyStateMachine, UnknownCauseCodeInTheCellIsAConfigurationError) {
  CellModel cell = test::cell("romp");
  cell.stop.categories.emplace_back("over_tenson", StopCategory::kSs1);
  try {
    const SafetyStateMachine m(cell);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cell romp: stops.rules: cause = \"over_tenson\""), std::string::npos) << what;
    EXPECT_NE(what.find("over_tension"), std::string::npos) << what;
  }
}

TEST(SafetyStateMachine, CellCannotLowerTheFloorsOfTheControlChain) {
  CellModel cell = test::cell("rowc");
  cell.stop.categories.emplace_back("service_lost.control", StopCategory::kSs1);
  cell.stop.categories.emplace_back("deadline_missed.drive_command", StopCategory::kSs1);
  cell.stop.categories.emplace_back("service_lost.gateway", StopCategory::kSs1);
  const StopCategoryTable table(cell);
  EXPECT_EQ(table.service_lost(SafetyService::kControl), SafetyStopCategory::kSto);
  EXPECT_EQ(table.deadline(SafetyTopic::kDriveCommand), SafetyStopCategory::kSto);
  EXPECT_EQ(table.service_lost(SafetyService::kGateway), SafetyStopCategory::kSs1);
}

TEST(SafetyStateMachine, Ss1MinimumTimeKeepsStoppingForTheWindowAtRest) {
  // Added for cdpr-safety: with ss1_min_time = the fixed window, an operator SS1 at rest stays
  // STOPPING for the whole window (the trajectory's ramp runs to its end), then STOPPED.
  const CellModel& cell = test::cell("romp");
  SafetyOptions options = SafetyOptions::from_cell(cell);
  options.ss1_min_time = options.ss1_window;
  SafetyHarness h(cell, options);
  h.start();
  h.stop_moving();
  h.in.requests.emergency_stop = EmergencyStopRequest{SafetyStopCategory::kSs1, OperatorName("bob")};
  (void)h.step();
  ASSERT_EQ(h.out.state, SafetyStateKind::kStopping);
  const int window_cycles = static_cast<int>(options.ss1_window * cell.control.rate);
  h.steps(window_cycles - 2);
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopping) << "STOPPED before the window at rest";
  h.steps(4);
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopped);
  EXPECT_FALSE(h.out.escalated);
  EXPECT_EQ(h.count(SafetyCauseCode::kOther), 0);

  options.ss1_min_time = options.ss1_window + 0.01;
  EXPECT_THROW(SafetyStateMachine(cell, options), std::invalid_argument);
}

TEST(SafetyStateMachine, InfeasibleDistributionKeepsTheSoftStopOfTheCell) {
  // An infeasible distribution that lasts does not turn a cell's SS1 for it into STO: the soft
  // stop ends at rest (or escalates by the window + margin). ROMP's cell file stops it with SS1
  // (ROWC's with STO: see CellFilesGiveTheExpectedCategories).
  SafetyHarness h("romp");
  h.start();
  h.in.tda_feasible = false;
  h.steps(100);  // 200 ms infeasible
  ASSERT_EQ(h.out.state, SafetyStateKind::kStopping);
  EXPECT_EQ(h.out.stop_category, SafetyStopCategory::kSs1);
  h.stop_moving();
  h.steps(20);
  EXPECT_EQ(h.out.state, SafetyStateKind::kStopped);
  EXPECT_FALSE(h.out.escalated);
  EXPECT_EQ(h.count(SafetyCauseCode::kOther), 0);
}

}  // namespace
}  // namespace cdpr
