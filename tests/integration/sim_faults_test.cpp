// Fault injection through SimCommand while a test-side controller holds the ROMP platform.
// A SimCommand written and acknowledged before the DriveCommand answering cycle k applies to the
// step k -> k+1 (lockstep), so the cycle of every effect is known.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "cdpr/integration/dds_probe.hpp"
#include "cdpr/integration/drive_loop.hpp"
#include "cdpr/integration/test_environment.hpp"
#include "cdpr/integration/test_summary.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr::integration {
namespace {

using namespace std::chrono_literals;

Vec3 position_of(const cdpr_SimTruth& truth) { return {truth.position[0], truth.position[1], truth.position[2]}; }

class SimFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    // inject() waits for the acknowledgment (~100 ms on loopback) between two answers: a long
    // lockstep timeout keeps that from counting as a missed command.
    sim_pid_ = group_.start(sim_process(env_, {.mode = "lockstep", .lockstep_timeout_ms = 2000}));
    const auto ready = group_.wait_ready({"sim"}, kReadyTimeout);
    ASSERT_TRUE(ready) << ready.message;
    ASSERT_TRUE(loop_.wait_for_sim(kDiscoveryTimeout));
    ASSERT_TRUE(faults_.wait_for_readers(1, kDiscoveryTimeout));
    hold_.emplace(cell_, loop_.first_tension());
    p0_ = position_of(loop_.first_truth());
    ASSERT_TRUE(loop_.answer(50, *hold_, 60s).reached);
  }
  void TearDown() override {
    group_.stop_all();
    EXPECT_FALSE(launch::process_alive(sim_pid_));
  }

  // Writes `command` and waits until the sim has it, so it applies to the next step.
  void inject(cdpr_SimCommand command) {
    command.request_id = ++request_id_;
    ASSERT_EQ(faults_.write(command), dds::WriteResult::ok);
    ASSERT_TRUE(faults_.wait_for_acknowledgments(kDiscoveryTimeout));
  }

  const CellModel& cell_ = test::cell("romp");
  TestEnvironment env_{"romp"};
  launch::ProcessGroup group_{env_.group_options()};
  DdsProbe probe_{env_};
  DriveLoop loop_{probe_};
  dds::Writer<cdpr_SimCommand> faults_{probe_.writer<cdpr_SimCommand>()};
  std::optional<HoldPolicy> hold_;
  Vec3 p0_ = Vec3::Zero();
  pid_t sim_pid_ = -1;
  std::uint64_t request_id_ = 0;
};

TEST_F(SimFaults, CableBreakDropsThatTensionToZeroForGood) {
  TestSummary summary;
  const std::uint64_t injected_at = loop_.last_state().cycle;
  cdpr_SimCommand command{};
  command.fault = cdpr_SIM_FAULT_CABLE_BREAK;
  command.index = 2;
  inject(command);  // applies to the step from injected_at (the sim waits for its answer)
  ASSERT_TRUE(loop_.answer(1, *hold_, 30s).reached);
  ASSERT_EQ(loop_.last_state().cycle, injected_at + 1);
  EXPECT_EQ(loop_.last_truth().cycle, injected_at + 1);
  EXPECT_EQ(loop_.last_truth().tension[2], 0.0);
  EXPECT_TRUE(loop_.last_truth().slack[2]);
  loop_.reset_truth_stats();  // from here on every SimTruth is after the break
  ASSERT_TRUE(loop_.answer(200, *hold_, 60s).reached);
  const TruthStats& stats = loop_.truth_stats();
  EXPECT_EQ(stats.tension_max(2), 0.0) << "cable 3 carries tension after the break";
  EXPECT_GT(loop_.last_truth().tension[0], 0.0);
  // The sensor of the broken cable reads about zero too (noise sigma 5 N, clipped at 0).
  EXPECT_LT(loop_.last_tension().t[2], 30.0);
  summary["injected_at_cycle"] = injected_at;
  summary.add_truth("after_break", stats, p0_);
}

TEST_F(SimFaults, MotorFaultStuckSensorPushAndClear) {
  TestSummary summary;
  cdpr_SimCommand motor{};
  motor.fault = cdpr_SIM_FAULT_MOTOR_FAULT;
  motor.index = 1;
  inject(motor);
  cdpr_SimCommand stuck{};
  stuck.fault = cdpr_SIM_FAULT_STUCK_SENSOR;
  stuck.index = 4;
  inject(stuck);
  loop_.tension_history().clear();
  ASSERT_TRUE(loop_.answer(20, *hold_, 30s).reached);
  const cdpr_DriveState& state = loop_.last_state();
  EXPECT_NE(state.drive_fault[1] & cdpr_DRIVE_FAULT_MOTOR, 0U);
  EXPECT_FALSE(state.enabled[1]);
  EXPECT_TRUE(state.enabled[0]);
  EXPECT_EQ(state.drive_fault[0], 0U);
  // The stuck sensor repeats one value; a healthy one is noisy (sigma 5 N).
  const auto& history = loop_.tension_history();
  ASSERT_GE(history.size(), 10U);
  double stuck_spread = 0.0;
  double healthy_spread = 0.0;
  for (std::size_t k = history.size() - 10; k < history.size(); ++k) {
    stuck_spread = std::max(stuck_spread, std::abs(history[k].t[4] - history.back().t[4]));
    healthy_spread = std::max(healthy_spread, std::abs(history[k].t[5] - history.back().t[5]));
  }
  EXPECT_EQ(stuck_spread, 0.0);
  EXPECT_GT(healthy_spread, 0.0);
  summary["motor_fault_bits"] = state.drive_fault[1];

  // A lateral push (step of 300 N along +y) moves the held platform along +y.
  const double y_before = loop_.last_truth().position[1];
  cdpr_SimCommand push{};
  push.fault = cdpr_SIM_FAULT_PUSH_WRENCH_RAMP;
  push.index = -1;
  push.wrench[1] = 300.0;
  inject(push);
  ASSERT_TRUE(loop_.answer(250, *hold_, 60s).reached);
  const double y_pushed = loop_.last_truth().position[1];
  EXPECT_GT(y_pushed - y_before, 1e-4) << "push of 300 N did not move the platform";
  summary["push"] = {{"force_n", 300.0}, {"y_displacement_m", y_pushed - y_before}};

  // CLEAR -1: drive 2 healthy again (its enable follows the command), sensor live, push gone.
  cdpr_SimCommand clear{};
  clear.fault = cdpr_SIM_FAULT_CLEAR;
  clear.index = -1;
  inject(clear);
  loop_.tension_history().clear();
  ASSERT_TRUE(loop_.answer(250, *hold_, 60s).reached);
  EXPECT_EQ(loop_.last_state().drive_fault[1], 0U);
  EXPECT_TRUE(loop_.last_state().enabled[1]);
  const auto& after = loop_.tension_history();
  ASSERT_GE(after.size(), 2U);
  EXPECT_NE(after[after.size() - 1].t[4], after[after.size() - 2].t[4]);
  summary["after_clear_y_offset_m"] = loop_.last_truth().position[1] - y_before;
}

}  // namespace
}  // namespace cdpr::integration
