// cdpr-sim in lockstep on ROMP, driven by a test-side holding controller (DriveLoop + HoldPolicy):
// the platform stays put, and when the commands stop the drives go to STO + brakes within the
// command deadline of 5 cycles, counted on the drive clock, without the platform falling.

#include <gtest/gtest.h>
#include <sys/wait.h>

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

TEST(SimLockstep, HoldsThePlatformAndStopsWithStoAndBrakesWhenCommandsStop) {
  TestSummary summary;
  const CellModel& cell = test::cell("romp");
  TestEnvironment env("romp");
  launch::ProcessGroup group(env.group_options());
  const pid_t sim_pid = group.start(sim_process(env, {.mode = "lockstep", .lockstep_timeout_ms = 20}));
  const auto ready = group.wait_ready({"sim"}, kReadyTimeout);
  ASSERT_TRUE(ready) << ready.message;

  DdsProbe probe(env);
  DriveLoop loop(probe);
  ASSERT_TRUE(loop.wait_for_sim(kDiscoveryTimeout));

  // Cycle 0: at rest, drives disabled, brakes engaged, no STO.
  const cdpr_DriveState& first = loop.last_state();
  EXPECT_EQ(first.cycle, 0U);
  EXPECT_EQ(first.stamp_ns, 0);
  EXPECT_EQ(first.period_ns, 2'000'000U);
  EXPECT_FALSE(first.sto);
  for (int i = 0; i < 8; ++i) {
    EXPECT_TRUE(first.brake_engaged[i]) << i;
    EXPECT_FALSE(first.enabled[i]) << i;
  }
  const Vec3 p0 = position_of(loop.first_truth());
  EXPECT_NEAR(p0.y(), cell.home.position.y(), 1e-9);
  EXPECT_NEAR(p0.z(), cell.home.position.z(), 1e-9);

  // Hold for 1000 cycles (2 s of drive time).
  HoldPolicy hold(cell, loop.first_tension());
  loop.reset_truth_stats();
  const LoopResult held = loop.answer(1000, hold, 120s);
  ASSERT_TRUE(held.reached) << "answered " << held.answered << " cycles, last " << held.last_cycle;
  const cdpr_DriveState& holding = loop.last_state();
  EXPECT_EQ(holding.cycle, 1000U);  // cycles 0 .. 999 answered, 1000 waits for its answer
  EXPECT_EQ(holding.stamp_ns, static_cast<std::int64_t>(holding.cycle) * 2'000'000);  // the one clock
  EXPECT_FALSE(holding.sto);
  for (int i = 0; i < 8; ++i) {
    EXPECT_TRUE(holding.enabled[i]) << i;
    EXPECT_FALSE(holding.brake_engaged[i]) << i;
    EXPECT_EQ(holding.drive_fault[i], 0U) << i;
  }
  const TruthStats hold_stats = loop.truth_stats();
  EXPECT_GT(hold_stats.samples, 900U);
  EXPECT_FALSE(hold_stats.any_slack());
  EXPECT_GT(hold_stats.tension_min.minCoeff(), 100.0);
  EXPECT_LT(hold_stats.max_excursion(p0), 1e-3);  // [m] the platform stays put
  summary.add_truth("hold", hold_stats, p0);
  summary["hold"]["cycles"] = held.answered;
  summary["feedforward_nm"] = std::vector<double>(hold.feedforward().data(), hold.feedforward().data() + 8);

  // Every cycle answered: the sim advanced once per command, no cycle skipped.
  std::uint64_t previous = 0;
  std::uint64_t gaps = 0;
  for (const DriveRecord& r : loop.history()) {
    if (r.cycle > previous + 1) ++gaps;
    previous = std::max(previous, r.cycle);
  }
  EXPECT_EQ(gaps, 0U);

  // Stop answering: STO within 5 cycles of the first unanswered cycle, then the brakes.
  const std::uint64_t last_answered = *loop.last_answered();
  const std::uint64_t first_unanswered = last_answered + 1;
  const auto brake_cycles = static_cast<std::uint64_t>(std::ceil(cell.stop.brake_delay * cell.control.rate));
  loop.reset_truth_stats();
  const LoopResult stopped = loop.observe(0, 30s, [](const cdpr_DriveState& s) {
    return s.sto && std::all_of(std::begin(s.brake_engaged), std::end(s.brake_engaged), [](bool b) { return b; });
  });
  ASSERT_TRUE(stopped.reached) << "no STO + brakes, last cycle " << stopped.last_cycle;
  std::optional<std::uint64_t> sto_cycle;
  std::optional<std::uint64_t> brake_cycle;
  std::uint32_t sto_faults = 0;
  for (const DriveRecord& r : loop.history()) {
    if (r.cycle <= last_answered) continue;
    if (r.sto && !sto_cycle) {
      sto_cycle = r.cycle;
      sto_faults = r.fault_bits;
    }
    if (r.all_brakes && !brake_cycle) brake_cycle = r.cycle;
  }
  ASSERT_TRUE(sto_cycle && brake_cycle);
  EXPECT_LE(*sto_cycle - first_unanswered, 5U) << "STO at cycle " << *sto_cycle << ", first unanswered " << first_unanswered;
  EXPECT_GE(*sto_cycle - first_unanswered, 4U) << "held commands must bridge short gaps";
  EXPECT_NE(sto_faults & cdpr_DRIVE_FAULT_COMMAND_WATCHDOG, 0U);
  EXPECT_LE(*brake_cycle - *sto_cycle, brake_cycles + 1);

  // After the stop the platform does not fall (brakes hold; a little sag while they engage).
  const LoopResult after = loop.observe(250, 30s);
  EXPECT_TRUE(after.reached);
  const TruthStats stop_stats = loop.truth_stats();
  const double z_drop = p0.z() - stop_stats.position_min.z();
  EXPECT_LT(z_drop, 3e-3) << "platform fell " << z_drop << " m";
  EXPECT_FALSE(stop_stats.any_slack());
  summary.add_truth("after_stop", stop_stats, p0);
  summary["stop"] = {{"last_answered_cycle", last_answered},
                     {"sto_cycle", *sto_cycle},
                     {"cycles_to_sto", *sto_cycle - first_unanswered},
                     {"brakes_engaged_cycle", *brake_cycle},
                     {"cycles_sto_to_brakes", *brake_cycle - *sto_cycle},
                     {"z_drop_m", z_drop}};

  // The sim reports READY (no controller) and stops cleanly on SIGTERM: final state braked.
  const auto status = group.last_status("sim");
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(status->state, runtime::LifecycleState::ready) << status->message;
  EXPECT_TRUE(group.stop("sim", 10s));
  const auto info = group.info("sim");
  EXPECT_EQ(info.exit_code, 0) << group.stderr_tail("sim");
  (void)loop.observe(0, 1s);
  EXPECT_TRUE(loop.last_state().sto);
  EXPECT_TRUE(std::all_of(std::begin(loop.last_state().brake_engaged), std::end(loop.last_state().brake_engaged),
                          [](bool b) { return b; }));
  EXPECT_FALSE(launch::process_alive(sim_pid));
}

TEST(SimLockstep, SameSeedAndCommandsGiveTheSameTrajectory) {
  // Lockstep is deterministic: two runs answered identically report identical motor angles.
  const CellModel& cell = test::cell("romp");
  std::array<std::vector<double>, 2> runs;
  for (auto& run : runs) {
    TestEnvironment env("romp");
    launch::ProcessGroup group(env.group_options());
    const pid_t sim_pid = group.start(sim_process(env, {.mode = "lockstep", .load = "M2", .seed = 7U}));
    const auto ready = group.wait_ready({"sim"}, kReadyTimeout);
    ASSERT_TRUE(ready) << ready.message;
    DdsProbe probe(env);
    DriveLoop loop(probe);
    ASSERT_TRUE(loop.wait_for_sim(kDiscoveryTimeout));
    // A fixed torque offset on cable 1 so that the platform moves.
    CableVector feedforward;
    for (int i = 0; i < 8; ++i) feedforward(i) = cell.drives[static_cast<std::size_t>(i)].length_per_radian() * loop.first_truth().tension[i];
    feedforward(0) += 0.3;
    HoldPolicy hold(cell, feedforward);
    ASSERT_TRUE(loop.answer(300, hold, 60s).reached);  // cycles 0 .. 299 answered
    const cdpr_DriveState& s = loop.last_state();
    ASSERT_EQ(s.cycle, 300U);
    for (int i = 0; i < 8; ++i) run.push_back(s.q[i]);
    for (int i = 0; i < 8; ++i) run.push_back(s.torque_measured[i]);
    EXPECT_STREQ(loop.last_truth().attached_plate_id, "M2");
    EXPECT_NEAR(loop.last_truth().payload_mass, 249.0, 1e-9);
    EXPECT_TRUE(group.stop_all().empty());
    EXPECT_FALSE(launch::process_alive(sim_pid));
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (std::size_t i = 0; i < runs[0].size(); ++i) EXPECT_EQ(runs[0][i], runs[1][i]) << i;
}

}  // namespace
}  // namespace cdpr::integration
