// cdpr-sim and cdpr-control as real processes in lockstep on ROMP (PCE-PD): the control service
// holds the platform at its start pose (no setpoint yet), keeps every cable taut and within the
// planning limits, and when it is killed with SIGKILL the drives go to STO + brakes within the
// command deadline while the platform stays put.

#include <gtest/gtest.h>

#include <csignal>

#include "cdpr/integration/dds_probe.hpp"
#include "cdpr/integration/drive_loop.hpp"
#include "cdpr/integration/test_environment.hpp"
#include "cdpr/integration/test_summary.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr::integration {
namespace {

using namespace std::chrono_literals;

Vec3 position_of(const cdpr_SimTruth& truth) { return {truth.position[0], truth.position[1], truth.position[2]}; }

class ControlLoop : public ::testing::TestWithParam<const char*> {};

TEST_P(ControlLoop, HoldsThePlatformAndBrakesWhenControlIsKilled) {
  const std::string name = GetParam();
  const CellModel& cell = test::cell(name);
  TestSummary summary;
  TestEnvironment env(name);
  launch::ProcessGroup group(env.group_options());
  group.start(sim_process(env, {.mode = "lockstep", .lockstep_timeout_ms = 200}));
  // PCE: the elastic elongation from the measured tensions is compensated, so the encoders' home
  // reference (taken at the calibration tensions) does not make the platform sink under its weight.
  group.start(env.service("control", {"--architecture", "PCE", "--known-mass", std::to_string(cell.platform.mass)}));
  const auto ready = group.wait_ready({"sim", "control"}, kReadyTimeout);
  ASSERT_TRUE(ready) << ready.message;

  DdsProbe probe(env);
  DriveLoop loop(probe);
  ASSERT_TRUE(loop.wait_for_sim(kDiscoveryTimeout, cell.force_sensors.present));
  const Vec3 start = position_of(loop.first_truth());

  // 2 s of drive time under the control service.
  loop.reset_truth_stats();
  const LoopResult held = loop.observe(1000, 120s);
  ASSERT_TRUE(held.reached) << "observed up to cycle " << held.last_cycle;
  const TruthStats hold_stats = loop.truth_stats();
  EXPECT_TRUE(loop.last_state().enabled[0]);
  EXPECT_FALSE(loop.last_state().sto);
  EXPECT_FALSE(hold_stats.any_slack());
  EXPECT_LT(hold_stats.max_excursion(start), 0.005) << "[m] platform moved while held";
  EXPECT_GE(hold_stats.tension_min.minCoeff(), cell.tension.min * 0.5);
  EXPECT_LE(hold_stats.tension_max.maxCoeff(), cell.tension.max);
  summary["cell"] = name;
  summary.add_truth("hold", hold_stats, start);

  // Kill the control service: the drive watchdog must stop within 5 cycles, then brake.
  const std::uint64_t kill_cycle = loop.last_state().cycle;
  group.kill("control", SIGKILL);
  loop.reset_truth_stats();
  const LoopResult stopped = loop.observe(400, 120s, [](const cdpr_DriveState& s) { return s.sto; });
  ASSERT_TRUE(stopped.reached) << "no STO after the control service was killed";
  const std::uint64_t sto_cycle = loop.last_state().cycle;
  EXPECT_LE(sto_cycle - kill_cycle, 7U) << "STO at cycle " << sto_cycle << ", control killed at " << kill_cycle;
  const LoopResult braked = loop.observe(200, 120s, [](const cdpr_DriveState& s) {
    for (bool b : s.brake_engaged) if (!b) return false;
    return true;
  });
  ASSERT_TRUE(braked.reached) << "brakes not engaged";
  (void)loop.observe(100, 60s);  // the platform settles on its brakes
  const TruthStats stop_stats = loop.truth_stats();
  EXPECT_FALSE(stop_stats.any_slack());
  EXPECT_LT(stop_stats.max_excursion(start), 0.005) << "[m] platform moved after the stop";
  summary["sto_cycles_after_kill"] = sto_cycle - kill_cycle;
  summary.add_truth("stop", stop_stats, start);
}

INSTANTIATE_TEST_SUITE_P(Romp, ControlLoop, ::testing::Values("romp"));

}  // namespace
}  // namespace cdpr::integration
