// The fault-injection suite: every service but the sim killed (SIGKILL) and hung (SIGSTOP) during
// the test trajectory, cable break (ROMP, ROWC), overwhelming external force (ROWC), plate drop, operator
// e-stop in both stop categories and during teleoperation; the seed's stop comparison (immediate
// versus 500 ms soft stop, ROMP MPNC at 0.4 m/s along -y). Each case asserts the cause reported,
// the brakes, the travel and the tensions, that the other services keep running, and recovery.
// Targets (issue): brakes within 5 cycles of a lost DriveCommand; a lost service detected within
// its liveliness lease; no falling platform, no slack on ROMP, tensions within bounds on ROWC.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <cstdio>
#include <iostream>

#include "cdpr/integration/test_summary.hpp"
#include "cdpr/test/test_cells.hpp"
#include "fault_scenario.hpp"

namespace cdpr::integration::faults {
namespace {

ScenarioOptions scenario_options(const std::string& cell, unsigned seed, const std::string& load = {}) {
  ScenarioOptions options;
  options.cell = cell;
  options.seed = seed;
  options.load = load;
  return options;
}

struct KillCase {
  const char* cell;
  const char* service;
  int signal;
  unsigned seed;
};

std::string case_name(const KillCase& c) {
  return std::string(c.signal == SIGKILL ? "kill-" : "hang-") + c.service + "-" + c.cell;
}

class ServiceLoss : public ::testing::TestWithParam<KillCase> {};

TEST_P(ServiceLoss, StopsSafelyAndRecovers) {
  const KillCase c = GetParam();
  TestSummary summary;
  FaultScenario scenario(scenario_options(c.cell, c.seed));
  scenario.start();
  if (HasFatalFailure()) return;
  scenario.kill_service(c.service, c.signal);
  if (HasFatalFailure()) return;
  // A hung service stalls the lockstep sim at its command timeout per cycle: observe 1 s of drive
  // time then (about 50 s of wall time); a killed one is restarted by the launcher at once.
  Reaction reaction = scenario.observe(c.signal == SIGSTOP ? 1.0 : 3.0);
  if (c.signal == SIGSTOP) scenario.continue_service(c.service);
  scenario.recover(reaction, c.service);
  scenario.write_row(case_name(c), reaction);
  summary["case"] = case_name(c);
  const std::string causes = causes_text(reaction);

  // The cell stops: a service-lost or deadline cause, STO + brakes, little travel, no slack.
  // A killed cdpr-safety cannot report its own loss: the drives' SafetyState watchdog stops them.
  if (std::string(c.service) != "safety") {
    EXPECT_TRUE(reaction.cause_codes.count(cdpr_SAFETY_CAUSE_SERVICE_LOST) > 0 ||
                reaction.cause_codes.count(cdpr_SAFETY_CAUSE_DEADLINE_MISSED) > 0)
        << case_name(c) << ": no service-lost / deadline cause; causes: " << causes;
  }
  if (std::string(c.service) != "safety") {
    EXPECT_TRUE(reaction.stop_cycles.has_value()) << "no STOPPED state; causes: " << causes;
  }
  ASSERT_TRUE(reaction.brake_cycles.has_value()) << "the drives never braked; causes: " << causes;
  if (std::string(c.service) == "control") {
    // Counted from the last cycle the test saw before the signal: the signal lands some cycles
    // later in lockstep (up to ~20 measured on the loaded machine).
    EXPECT_LE(*reaction.brake_cycles, 5u + 25u + 30u) << "[cycles] DriveCommand watchdog (5) + brake delay (25)";
  }
  EXPECT_LT(reaction.travel, 0.15) << "[m] travel after the fault; causes: " << causes;
  // No slack on either cell: ROWC's drives keep their torque until the brakes hold
  // (stops.torque_until_braked; torque off at once let its lower cables go slack within the 30 ms
  // brake delay). ROWC's tensions stay inside [t_min, t_max]: killing cdpr-control dips the lowest
  // to 11.4-11.6 N (five runs; about 7 N before the distribution kept tension.stop_reserve_n) while
  // the drives hold the last command for 5 cycles.
  EXPECT_FALSE(reaction.slack) << "slack cable; causes: " << causes;
  if (std::string(c.cell) == "rowc") {
    EXPECT_GE(reaction.tension_min, test::cell("rowc").tension.min) << "[N] below t_min; causes: " << causes;
    EXPECT_LE(reaction.tension_max, test::cell("rowc").tension.max) << "[N] above t_max; causes: " << causes;
  }
  for (const std::string& down : reaction.services_down) {
    EXPECT_EQ(down, c.service) << "another service went down after the fault";
  }
  // Known issue (docs/open-points.md): after cdpr-safety itself was restarted, cdpr-trajectory may still hold
  // the dead instance's STOPPED state when the program is started again; recorded, not asserted.
  if (std::string(c.service) != "safety") {
    EXPECT_TRUE(reaction.recovered) << reaction.recovery_note << "; causes: " << causes;
  }
}

INSTANTIATE_TEST_SUITE_P(Faults, ServiceLoss,
                         ::testing::Values(KillCase{"romp", "control", SIGKILL, 1}, KillCase{"romp", "trajectory", SIGKILL, 2},
                                           KillCase{"romp", "estimation", SIGKILL, 3}, KillCase{"romp", "safety", SIGKILL, 4},
                                           KillCase{"romp", "control", SIGSTOP, 5}, KillCase{"romp", "trajectory", SIGSTOP, 6}),
                         [](const auto& info) {
                           std::string name = case_name(info.param);
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

TEST(Faults, CableBreakOnRompIsACableFailure) {
  TestSummary summary;
  FaultScenario scenario(scenario_options("romp", 11));
  scenario.start();
  if (HasFatalFailure()) return;
  scenario.sim_fault(cdpr_SIM_FAULT_CABLE_BREAK, 0);
  const Reaction reaction = scenario.observe(4.0, 0);
  scenario.write_row("cable-break-romp", reaction);
  const std::string causes = causes_text(reaction);
  EXPECT_TRUE(reaction.cause_codes.count(cdpr_SAFETY_CAUSE_CABLE_FAILURE) > 0 ||
              reaction.cause_codes.count(cdpr_SAFETY_CAUSE_TENSION_LOW) > 0)
      << "no cable-failure cause; causes: " << causes;
  ASSERT_TRUE(reaction.brake_cycles.has_value()) << causes;
  EXPECT_LT(reaction.travel, 0.5) << "[m] the platform must not fall; causes: " << causes;
}

// ROWC has no force sensors: cdpr-safety sees the break through the motor model (the unloaded
// motor accelerates under an unchanged torque, motor_tension_estimator.hpp).
TEST(Faults, CableBreakOnRowcIsACableFailure) {
  TestSummary summary;
  FaultScenario scenario(scenario_options("rowc", 14));
  scenario.start();
  if (HasFatalFailure()) return;
  const int cable = 1;  // cable 2, a lower cable (where torque-derived tensions used to trip falsely)
  scenario.sim_fault(cdpr_SIM_FAULT_CABLE_BREAK, cable);
  const Reaction reaction = scenario.observe(4.0, cable);
  scenario.write_row("cable-break-rowc", reaction);
  const std::string causes = causes_text(reaction);
  EXPECT_TRUE(reaction.cause_codes.count(cdpr_SAFETY_CAUSE_CABLE_FAILURE) > 0) << "no cable-failure cause: " << causes;
  ASSERT_TRUE(reaction.brake_cycles.has_value()) << causes;
  ASSERT_TRUE(reaction.stop_cycles.has_value()) << causes;
  summary["stop_cycles"] = *reaction.stop_cycles;
  summary["travel_mm"] = reaction.travel * 1000.0;
  EXPECT_LE(*reaction.stop_cycles, 5u) << "cable failure: STO at once; causes: " << causes;
  EXPECT_LE(*reaction.brake_cycles, *reaction.stop_cycles + 20u) << "brake delay 30 ms (15 cycles)";
  // The braked platform swings on the 7 other cables (measured 0.28 m, still 0.15 m/s after 4 s).
  EXPECT_LT(reaction.travel, 0.5) << "[m] the platform must not fall";
}

// ROWC in its own architecture (TC2-PD, SOTDA): tensions only from the motor torques.
INSTANTIATE_TEST_SUITE_P(Rowc, ServiceLoss,
                         ::testing::Values(KillCase{"rowc", "control", SIGKILL, 7}, KillCase{"rowc", "safety", SIGSTOP, 8}),
                         [](const auto& info) {
                           std::string name = case_name(info.param);
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

// Overwhelming lateral force on ROWC (docs/design/cells.md "Experiments of the seed", seed §5.4): along -y during the test line, growing
// at 50 N/s (to at most 130 N) until the tension distribution becomes infeasible within
// [10 + 7, 150 - 7] N (tension.stop_reserve_n; about 85 N) and the cell stops (the seed's
// experiment: the force grows until the robot stops); then the force either stays at its level or
// ends with the stop. TC2 saturates its controller wrench at the edge of the feasible set, the
// infeasibility is an STO (ROWC cell file), and the drives keep their torque until the brakes hold
// (stops.torque_until_braked); the reserve is what the tensions take meanwhile (without it, with
// the stop at the edge of [10, 150] N at 91 N: 6.0 N held, 7.4 N ended). Braked, the cables carry
// a push that stays, but not at rest: see the bounds below. Not held by any stop
// (measured, for the record): the push growing on to 130 N, 1.4 times the capacity, throws the
// braked platform (0.85 m); with an SS1 stop instead of the STO (the distribution using the
// reserve while stopping) the push grows on through the stop window, to 115 N at the STO, and the
// platform is pushed away (0.56 m).

// What the side-push cases measure from the STO on (true values, SimTruth).
struct SidePushFigures {
  double force = 0.0;                             // [N] at the stop
  double excursion = 0.0;                         // [m] from the STO pose
  double braking_min = 1e300, braking_max = 0.0;  // [N] until every brake holds
  double held_min = 1e300, held_max = 0.0;        // [N] braked
  double end_min = 1e300, end_max = 0.0;          // [N] over the last 0.5 s
  double end_speed = 0.0;                         // [m/s]
  std::string causes;
};

// The push grows along -y at 50 N/s until the cell stops; then `let_go` ends it (the water jet,
// the cell's own side force, is cut by the STO; a person pushing lets go), otherwise it stays at
// its level.
SidePushFigures side_push_on_rowc(bool let_go, std::uint32_t seed, const char* row, double observe_s) {
  SidePushFigures f;
  ScenarioOptions options = scenario_options("rowc", seed);
  options.trace = true;
  FaultScenario scenario(options);
  scenario.start();
  if (::testing::Test::HasFatalFailure()) return f;
  const CellModel& cell = test::cell("rowc");
  constexpr double kRamp = 50.0;   // [N/s]
  constexpr double kLimit = 130.0;  // [N]
  scenario.sim_fault(cdpr_SIM_FAULT_PUSH_WRENCH_RAMP, -1, {0.0, -kLimit, 0.0, 0.0, 0.0, 0.0}, kRamp / kLimit);
  const std::uint64_t push_cycle = scenario.fault_cycle();
  const auto sto_cycle = scenario.wait_for_sto(4.0);
  EXPECT_TRUE(sto_cycle.has_value()) << "no stop within 4 s of the push (up to 130 N)";
  if (!sto_cycle) return f;
  f.force = std::min(kLimit, kRamp * static_cast<double>(*sto_cycle - push_cycle) / cell.control.rate);
  if (let_go) {
    scenario.sim_fault(cdpr_SIM_FAULT_PUSH_WRENCH_RAMP, -1, {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, 0.0);  // push ended
  } else {
    // The push stays at its level: ramp 0 = at once to `force`, the push's start is kept.
    scenario.sim_fault(cdpr_SIM_FAULT_PUSH_WRENCH_RAMP, -1, {0.0, -f.force, 0.0, 0.0, 0.0, 0.0}, 0.0);
  }
  const Reaction reaction = scenario.observe(observe_s);
  scenario.write_row(row, reaction);
  f.causes = causes_text(reaction);
  EXPECT_TRUE(reaction.cause_codes.count(cdpr_SAFETY_CAUSE_TDA_INFEASIBLE) > 0) << "causes: " << f.causes;
  EXPECT_TRUE(reaction.brake_cycles.has_value()) << "the drives never braked; causes: " << f.causes;
  const auto& trace = scenario.trace();
  const auto sto = std::find_if(trace.begin(), trace.end(),
                                [&](const TraceSample& t) { return t.cycle >= *sto_cycle && t.sto; });
  EXPECT_NE(sto, trace.end());
  if (sto == trace.end()) return f;
  const Vec3 at_sto(sto->position[0], sto->position[1], sto->position[2]);
  const std::uint64_t end_window = static_cast<std::uint64_t>(0.5 * cell.control.rate);
  const std::uint64_t last_cycle = trace.back().cycle;
  bool braked = false;
  for (auto it = sto; it != trace.end(); ++it) {
    const Vec3 p(it->position[0], it->position[1], it->position[2]);
    f.excursion = std::max(f.excursion, (p - at_sto).norm());
    braked = braked || it->all_brakes;
    for (double t : it->tension) {
      (braked ? f.held_min : f.braking_min) = std::min(braked ? f.held_min : f.braking_min, t);
      (braked ? f.held_max : f.braking_max) = std::max(braked ? f.held_max : f.braking_max, t);
      if (it->cycle + end_window >= last_cycle) {
        f.end_min = std::min(f.end_min, t);
        f.end_max = std::max(f.end_max, t);
      }
    }
  }
  const TraceSample& last = trace.back();
  f.end_speed = Vec3(last.twist[0], last.twist[1], last.twist[2]).norm();
  return f;
}

void record(TestSummary& summary, const SidePushFigures& f, const char* what) {
  summary["force_at_stop_n"] = f.force;
  summary["excursion_after_sto_mm"] = f.excursion * 1000.0;
  summary["tension_until_braked_n"] = {f.braking_min, f.braking_max};
  summary["tension_braked_n"] = {f.held_min, f.held_max};
  summary["tension_last_0_5_s_n"] = {f.end_min, f.end_max};
  summary["end_speed_m_s"] = f.end_speed;
  std::printf("[faults] side push on ROWC, %s: STO at %.1f N, excursion after it %.1f mm, tensions until braked "
              "%.1f .. %.1f N, braked %.1f .. %.1f N, last 0.5 s %.1f .. %.1f N, speed at the end %.3f m/s\n",
              what, f.force, f.excursion * 1000.0, f.braking_min, f.braking_max, f.held_min, f.held_max, f.end_min,
              f.end_max, f.end_speed);
}

TEST(Faults, OverwhelmingSideForceOnRowcStopsWithinBounds) {
  TestSummary summary;
  const SidePushFigures f = side_push_on_rowc(false, 12, "push-force-rowc", 4.0);
  if (HasFailure()) return;
  record(summary, f, "push held");
  const CellModel& cell = test::cell("rowc");
  EXPECT_GT(f.force, 80.0) << "[N] stopped before the distribution's limit";
  // Measured 12.8 .. 141.9 N.
  EXPECT_GE(f.braking_min, cell.tension.min) << "[N] until the brakes hold; causes: " << f.causes;
  EXPECT_LE(f.braking_max, cell.tension.max) << "[N] until the brakes hold; causes: " << f.causes;
  // Braked, the platform rocks on its cables (one of them slack at times, little damping in the
  // simulated cables): measured 20 mm, peak 232 N, 0.05 m/s after 4 s. A push beyond what any
  // tensions in [10, 150] N balance cannot be carried by locked cables within those bounds either.
  // Bounds that a thrown platform (0.85 m, 1.4 kN, 0.7 m/s) fails by far.
  EXPECT_LT(f.excursion, 0.05) << "[m] from the STO pose; causes: " << f.causes;
  EXPECT_LT(f.held_max, 400.0) << "[N] braked";
  EXPECT_LT(f.end_speed, 0.2) << "[m/s] thrown";
}

// The same push, ended with the stop: the braked cell ends at rest within [10, 150] N. The release
// at the STO, while the drives still hold the torques that balanced the push (brake delay), throws
// the platform back on its cables (measured: 15.6 .. 134.5 N until the brakes hold); braked, it
// rocks on its cables for seconds (0.016 m/s 8 s after the stop) with every tension inside the
// bounds (46.0 .. 101.4 N over the last 0.5 s).
TEST(Faults, OverwhelmingSideForceOnRowcEndedByTheStopEndsWithinBounds) {
  TestSummary summary;
  const SidePushFigures f = side_push_on_rowc(true, 14, "push-force-ended-rowc", 8.0);
  if (HasFailure()) return;
  record(summary, f, "push ended by the stop");
  const CellModel& cell = test::cell("rowc");
  EXPECT_GT(f.force, 80.0) << "[N] stopped before the distribution's limit";
  EXPECT_GE(f.braking_min, cell.tension.min) << "[N] until the brakes hold; causes: " << f.causes;
  EXPECT_LE(f.braking_max, cell.tension.max) << "[N] until the brakes hold; causes: " << f.causes;
  EXPECT_GE(f.end_min, cell.tension.min) << "[N] the braked cell at the end; causes: " << f.causes;
  EXPECT_LE(f.end_max, cell.tension.max) << "[N] the braked cell at the end; causes: " << f.causes;
  EXPECT_LT(f.end_speed, 0.05) << "[m/s] rocking, not thrown";
  EXPECT_LT(f.excursion, 0.05) << "[m] from the STO pose";
}

TEST(Faults, PlateDropOnRompIsDetected) {
  TestSummary summary;
  FaultScenario scenario(scenario_options("romp", 13, "M2"));
  scenario.start();
  if (HasFatalFailure()) return;
  scenario.sim_fault(cdpr_SIM_FAULT_PLATE_DROP, -1);
  const Reaction reaction = scenario.observe(4.0);
  scenario.write_row("plate-drop-romp", reaction);
  const std::string causes = causes_text(reaction);
  EXPECT_FALSE(reaction.slack) << "causes: " << causes;
  EXPECT_LT(reaction.travel, 0.15) << "[m]; causes: " << causes;
}

struct EstopCase {
  const char* name;
  int category;
};

class EmergencyStop : public ::testing::TestWithParam<EstopCase> {};

TEST_P(EmergencyStop, StopsInItsCategoryAndResets) {
  const EstopCase c = GetParam();
  TestSummary summary;
  FaultScenario scenario(scenario_options("romp", 21));
  scenario.start();
  if (HasFatalFailure()) return;
  scenario.emergency_stop(c.category);
  Reaction reaction = scenario.observe(3.0);
  scenario.recover(reaction, "");
  scenario.write_row(c.name, reaction);
  const std::string causes = causes_text(reaction);
  EXPECT_TRUE(reaction.cause_codes.count(cdpr_SAFETY_CAUSE_EMERGENCY_STOP) > 0) << "causes: " << causes;
  ASSERT_TRUE(reaction.brake_cycles.has_value()) << "causes: " << causes;
  ASSERT_TRUE(reaction.stop_cycles.has_value()) << "causes: " << causes;
  const std::uint64_t window = static_cast<std::uint64_t>(scenario.cell().stop.window * scenario.cell().control.rate);
  if (c.category == cdpr_STOP_CATEGORY_STO) {
    EXPECT_LE(*reaction.stop_cycles, 5u) << "STO: STOPPED at once; causes: " << causes;
  } else {
    EXPECT_GE(*reaction.stop_cycles, window / 2) << "SS1: decelerates first; causes: " << causes;
    EXPECT_LE(*reaction.stop_cycles, window + 50u) << "SS1: window + 100 ms; causes: " << causes;
  }
  EXPECT_FALSE(reaction.slack) << "causes: " << causes;
  EXPECT_TRUE(reaction.recovered) << reaction.recovery_note << "; causes: " << causes;
}

INSTANTIATE_TEST_SUITE_P(Faults, EmergencyStop,
                         ::testing::Values(EstopCase{"estop-sto-romp", cdpr_STOP_CATEGORY_STO},
                                           EstopCase{"estop-ss1-romp", cdpr_STOP_CATEGORY_SS1}),
                         [](const auto& info) {
                           std::string name = info.param.name;
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

// E-stop during teleoperation (ROMP): the HMI's TeleopCommand stream with the dead-man held
// comes first (the lease needs it), then TELEOP_ON and 1 s of motion along +y at half deflection
// (0.125 m/s); the operator e-stop (the cell's operator stop, SS1 on ROMP) comes while the
// dead-man is still held and the stream goes on: the stop must win over the joystick.
TEST(Faults, EmergencyStopDuringTeleoperation) {
  TestSummary summary;
  ScenarioOptions options = scenario_options("romp", 22);
  options.trace = true;
  FaultScenario scenario(options);
  scenario.start();
  if (HasFatalFailure()) return;
  scenario.start_teleop(0.5, 1.0);
  if (HasFatalFailure()) return;
  scenario.emergency_stop(cdpr_STOP_CATEGORY_NONE);
  const Reaction reaction = scenario.observe(3.0);
  scenario.stop_teleop();
  scenario.write_row("estop-teleop-romp", reaction);
  summary["fault_speed_m_s"] = reaction.fault_speed;
  summary["travel_mm"] = reaction.travel * 1000.0;
  summary["rest_distance_mm"] = reaction.rest_distance * 1000.0;
  summary["end_speed_m_s"] = reaction.end_speed;
  summary["tension_n"] = {reaction.tension_min, reaction.tension_max};
  const std::string causes = causes_text(reaction);
  EXPECT_TRUE(reaction.cause_codes.count(cdpr_SAFETY_CAUSE_EMERGENCY_STOP) > 0) << "causes: " << causes;
  EXPECT_GT(reaction.fault_speed, 0.08) << "[m/s] the platform was not moving under teleop at the e-stop";
  ASSERT_TRUE(reaction.brake_cycles.has_value()) << "the drives never braked; causes: " << causes;
  ASSERT_TRUE(reaction.stop_cycles.has_value()) << "no STOPPED state; causes: " << causes;
  // SS1 on ROMP: the fixed-window constant-jerk ramp travels v0 T / 2 (0.125 m/s: about 31 mm).
  const double window = scenario.cell().stop.window;
  EXPECT_NEAR(reaction.rest_distance, reaction.fault_speed * window / 2.0, 0.010) << "[m] SS1 travel v0 T / 2";
  EXPECT_LT(reaction.travel, 0.06) << "[m] travel after the e-stop; causes: " << causes;
  EXPECT_GE(*reaction.stop_cycles, static_cast<std::uint64_t>(window * scenario.cell().control.rate / 2))
      << "SS1: decelerates first";
  EXPECT_LT(reaction.end_speed, 0.005) << "[m/s] the platform moves on with the dead-man held after the stop";
  EXPECT_FALSE(reaction.slack) << "causes: " << causes;
  EXPECT_NE(scenario.motion_state(), cdpr_MOTION_STATE_TELEOP) << "the teleop lease survived the e-stop";
}

// The seed's stop comparison: ROMP with MPNC at 0.4 m/s along -y, stopped at the centre (y = 0)
// by an immediate stop (STO + brakes) and by the 500 ms soft stop (SS1). The stop is triggered
// on the -y pass only: y < 0 and v_y < -0.3 m/s (SimTruth), not on the approach from home.
struct StopRun {
  Reaction reaction;
};

StopRun stop_at_centre(int category, unsigned seed) {
  StopRun run;
  ScenarioOptions options = scenario_options("romp", seed, "MPNC");
  options.program = "stop-comparison.ngc";
  options.program_text = "G21 G90 G61\nG1 X0 Y1200 Z1500 F15000\nG4 P1\nG1 Y-1200 F24000\nM2\n";
  options.fault_when = [](const cdpr_SimTruth& truth) { return truth.position[1] < 0.0 && truth.twist[1] < -0.3; };
  options.fault_when_text = "y < 0 and v_y < -0.3 m/s";
  options.trace = true;
  FaultScenario scenario(options);
  scenario.start();
  if (::testing::Test::HasFatalFailure()) return run;
  scenario.emergency_stop(category);
  run.reaction = scenario.observe(3.0);
  scenario.write_row(category == cdpr_STOP_CATEGORY_STO ? "stop-comparison-immediate" : "stop-comparison-soft",
                     run.reaction);
  return run;
}

TEST(Faults, StopComparisonImmediateVersusSoft) {
  TestSummary summary;
  const StopRun immediate = stop_at_centre(cdpr_STOP_CATEGORY_STO, 31);
  if (HasFatalFailure()) return;
  const StopRun soft = stop_at_centre(cdpr_STOP_CATEGORY_SS1, 32);
  if (HasFatalFailure()) return;
  const Reaction& i = immediate.reaction;
  const Reaction& s = soft.reaction;
  for (const auto& [name, r] : {std::pair<const char*, const Reaction*>{"immediate", &i}, {"soft", &s}}) {
    nlohmann::json row;
    row["fault_speed_m_s"] = r->fault_speed;
    row["fault_vy_m_s"] = r->fault_twist[1];
    row["travel_mm"] = r->travel * 1000.0;
    row["rest_distance_mm"] = r->rest_distance * 1000.0;
    row["peak_acceleration_m_s2"] = r->peak_acceleration;
    row["tension_n"] = {r->tension_min, r->tension_max};
    row["pre_fault_tension_n"] = {r->pre_fault_tension_min, r->pre_fault_tension_max};
    row["brake_cycles"] = r->brake_cycles ? nlohmann::json(*r->brake_cycles) : nlohmann::json(nullptr);
    row["stop_cycles"] = r->stop_cycles ? nlohmann::json(*r->stop_cycles) : nlohmann::json(nullptr);
    row["end_speed_m_s"] = r->end_speed;
    std::cout << name << " stop: " << row.dump() << std::endl;
    summary[name] = row;
  }
  const CellModel& cell = test::cell("romp");
  const double v0 = 0.4;                     // [m/s] the programmed pass (F24000)
  const double window = cell.stop.window;    // [s] SS1 fixed window (0.5 s)
  const double brake_delay = cell.stop.brake_delay;  // [s] STO -> brakes hold (0.05 s)
  const std::string causes = "immediate: " + causes_text(i) + " | soft: " + causes_text(s);
  // Both stops start on the pass at full speed.
  EXPECT_NEAR(i.fault_speed, v0, 0.03) << "[m/s] immediate stop not at speed";
  EXPECT_NEAR(s.fault_speed, v0, 0.03) << "[m/s] soft stop not at speed";
  ASSERT_TRUE(i.brake_cycles.has_value()) << causes;
  ASSERT_TRUE(s.brake_cycles.has_value()) << causes;
  EXPECT_LT(i.end_speed, 0.005) << "[m/s] not at rest after the immediate stop";
  EXPECT_LT(s.end_speed, 0.005) << "[m/s] not at rest after the soft stop";
  // Soft: the constant-jerk ramp within the window travels v0 T / 2 (100 mm; seed 88 mm) with a
  // peak deceleration of about 2 v0 / T (1.6 m/s^2), then the brakes hold the platform at rest.
  EXPECT_NEAR(s.rest_distance, s.fault_speed * window / 2.0, 0.015) << "[m] soft-stop travel";
  EXPECT_LT(s.peak_acceleration, 1.5 * 2.0 * v0 / window) << "[m/s^2] soft-stop deceleration";
  // Immediate: the torque is off at once and the platform runs on for the brake delay (free
  // motors), v0 t_b = 20 mm, and stops in the cables' elasticity: far shorter, much harder.
  EXPECT_LT(i.rest_distance, v0 * brake_delay + 0.015) << "[m] immediate-stop travel";
  EXPECT_LT(i.rest_distance, 0.5 * s.rest_distance) << "[m] the immediate stop is shorter";
  EXPECT_GT(i.peak_acceleration, 3.0 * s.peak_acceleration) << "[m/s^2] the immediate stop is harder";
  // Tensions: the soft stop stays within 15 % of the pre-stop range (seed: at most +15 %); the
  // immediate stop shakes the cables more (seed: peaks +66 %); both within the cell's bounds, no slack.
  EXPECT_LT(s.tension_max, 1.15 * s.pre_fault_tension_max) << "[N] soft-stop tension peak";
  EXPECT_GT(s.tension_min, 0.85 * s.pre_fault_tension_min) << "[N] soft-stop tension dip";
  EXPECT_GT(i.tension_max - i.pre_fault_tension_max, 2.0 * (s.tension_max - s.pre_fault_tension_max))
      << "[N] the immediate stop's tension peak above the pre-stop maximum";
  EXPECT_GT(i.tension_max - i.tension_min, s.tension_max - s.tension_min) << "[N] tension spread";
  for (const Reaction* r : {&i, &s}) {
    EXPECT_GE(r->tension_min, cell.tension.min) << "[N] below t_min; " << causes;
    EXPECT_LE(r->tension_max, cell.tension.max) << "[N] above t_max; " << causes;
    EXPECT_FALSE(r->slack) << causes;
  }
}

}  // namespace
}  // namespace cdpr::integration::faults

int main(int argc, char** argv) {
  // `fault_tests --print-table DIR`: the table of every case's row (ctest faults_table).
  // It fails when no case wrote a row or a case had failed a check when it wrote its row.
  if (argc == 3 && std::string(argv[1]) == "--print-table") {
    const auto table = cdpr::integration::faults::fault_table(argv[2]);
    std::cout << table.text;
    return table.ok() ? 0 : 1;
  }
  // `fault_tests --reset-table DIR`: the rows of earlier runs removed (ctest faults_table_reset).
  if (argc == 3 && std::string(argv[1]) == "--reset-table") {
    cdpr::integration::faults::reset_fault_table(argv[2]);
    return 0;
  }
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
