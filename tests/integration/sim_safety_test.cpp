// SafetyState and the simulated drives (drive_supervisor.hpp): STOPPED is an STO, recovery needs
// the cause cleared and an enable edge, a SafetyState that goes stale after having been seen is an
// STO with DRIVE_FAULT_SAFETY_WATCHDOG, and --require-safety keeps the drives off until a
// SafetyState allows motion. The test plays cdpr-safety with its own SafetyState writer.

#include <gtest/gtest.h>

#include <algorithm>

#include "cdpr/integration/dds_probe.hpp"
#include "cdpr/integration/drive_loop.hpp"
#include "cdpr/integration/test_environment.hpp"
#include "cdpr/integration/test_summary.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr::integration {
namespace {

using namespace std::chrono_literals;

bool all_enabled(const cdpr_DriveState& s) {
  return std::all_of(std::begin(s.enabled), std::end(s.enabled), [](bool b) { return b; });
}

class SafetyPublisher {
 public:
  explicit SafetyPublisher(const DdsProbe& probe) : writer_(probe.writer<cdpr_SafetyState>()) {}
  bool wait_for_sim() { return writer_.wait_for_readers(1, kDiscoveryTimeout); }
  // `acknowledged`: wait until the sim has it (~100 ms on loopback: keep it out of the policy).
  void publish(cdpr_SafetyStateKind state, std::uint64_t cycle, bool acknowledged = true) {
    cdpr_SafetyState sample{};  // empty causes sequence
    sample.seq = ++seq_;
    sample.cycle = cycle;
    sample.state = state;
    sample.stop_category = state == cdpr_SAFETY_NORMAL ? cdpr_STOP_CATEGORY_NONE : cdpr_STOP_CATEGORY_STO;
    (void)writer_.write(sample);
    if (acknowledged) (void)writer_.wait_for_acknowledgments(kDiscoveryTimeout);
  }

 private:
  dds::Writer<cdpr_SafetyState> writer_;
  std::uint64_t seq_ = 0;
};

TEST(SimSafety, StoppedIsAnStoAndRecoveryNeedsAnEnableEdgeAndStaleSafetyStops) {
  TestSummary summary;
  const CellModel& cell = test::cell("romp");
  TestEnvironment env("romp");
  launch::ProcessGroup group(env.group_options());
  // A long lockstep timeout: the acknowledged publications between two answers never count as
  // missed commands.
  const pid_t sim_pid = group.start(sim_process(env, {.mode = "lockstep", .lockstep_timeout_ms = 2000}));
  const auto ready = group.wait_ready({"sim"}, kReadyTimeout);
  ASSERT_TRUE(ready) << ready.message;
  DdsProbe probe(env);
  DriveLoop loop(probe);
  SafetyPublisher safety(probe);
  ASSERT_TRUE(loop.wait_for_sim(kDiscoveryTimeout));
  ASSERT_TRUE(safety.wait_for_sim());
  HoldPolicy hold(cell, loop.first_tension());

  // A safety service that publishes NORMAL every 10 cycles (fresh on both clocks).
  cdpr_SafetyStateKind safety_state = cdpr_SAFETY_NORMAL;
  bool enable = true;
  const DriveLoop::Policy policy = [&](const cdpr_DriveState& s, cdpr_DriveCommand& c) {
    if (s.cycle % 10 == 0) safety.publish(safety_state, s.cycle, false);
    hold(s, c);
    c.enable = enable;
  };
  safety.publish(safety_state, 0);
  ASSERT_TRUE(loop.answer(100, policy, 60s).reached);
  EXPECT_TRUE(all_enabled(loop.last_state()));
  EXPECT_FALSE(loop.last_state().sto);

  // STOPPED: STO at once (no fault bit: a commanded stop).
  safety_state = cdpr_SAFETY_STOPPED;
  safety.publish(safety_state, loop.last_state().cycle);
  ASSERT_TRUE(loop.answer(20, policy, 30s, [](const cdpr_DriveState& s) { return s.sto; }).reached);
  EXPECT_EQ(loop.last_state().drive_fault[0] & (cdpr_DRIVE_FAULT_SAFETY_WATCHDOG | cdpr_DRIVE_FAULT_COMMAND_WATCHDOG), 0U);

  // NORMAL again: still STO while enable stays true (latched) ...
  safety_state = cdpr_SAFETY_NORMAL;
  safety.publish(safety_state, loop.last_state().cycle);
  ASSERT_TRUE(loop.answer(30, policy, 30s).reached);
  EXPECT_TRUE(loop.last_state().sto);
  // ... until an enable edge: false, then true.
  enable = false;
  ASSERT_TRUE(loop.answer(3, policy, 30s).reached);
  EXPECT_FALSE(loop.last_state().sto);
  EXPECT_FALSE(all_enabled(loop.last_state()));
  enable = true;
  ASSERT_TRUE(loop.answer(3, policy, 30s).reached);
  EXPECT_TRUE(all_enabled(loop.last_state()));
  EXPECT_FALSE(loop.last_state().sto);

  // The safety service dies: stale after > 100 ms and > 50 cycles -> STO + SAFETY_WATCHDOG.
  const std::uint64_t last_safety_cycle = loop.last_state().cycle;
  const auto silent_begin = std::chrono::steady_clock::now();
  const LoopResult stale = loop.answer(0, hold, 60s, [](const cdpr_DriveState& s) { return s.sto; });
  ASSERT_TRUE(stale.reached);
  const auto silent_ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - silent_begin).count();
  EXPECT_NE(loop.last_state().drive_fault[0] & cdpr_DRIVE_FAULT_SAFETY_WATCHDOG, 0U);
  EXPECT_GT(loop.last_state().cycle - last_safety_cycle, 50U);
  EXPECT_GE(silent_ms, 90);
  summary["stale"] = {{"cycles", loop.last_state().cycle - last_safety_cycle}, {"wall_ms", silent_ms}};
  EXPECT_TRUE(group.stop_all().empty());
  EXPECT_FALSE(launch::process_alive(sim_pid));
}

TEST(SimSafety, RequireSafetyKeepsTheDrivesOffUntilSafetyAllowsMotion) {
  const CellModel& cell = test::cell("romp");
  TestEnvironment env("romp");
  launch::ProcessGroup group(env.group_options());
  const pid_t sim_pid = group.start(sim_process(env, {.mode = "lockstep", .lockstep_timeout_ms = 2000, .require_safety = true}));
  const auto ready = group.wait_ready({"sim"}, kReadyTimeout);
  ASSERT_TRUE(ready) << ready.message;
  DdsProbe probe(env);
  DriveLoop loop(probe);
  SafetyPublisher safety(probe);
  ASSERT_TRUE(loop.wait_for_sim(kDiscoveryTimeout));
  ASSERT_TRUE(safety.wait_for_sim());
  HoldPolicy hold(cell, loop.first_tension());
  ASSERT_TRUE(loop.answer(50, hold, 30s).reached);
  EXPECT_TRUE(loop.last_state().sto);
  EXPECT_FALSE(all_enabled(loop.last_state()));
  EXPECT_TRUE(std::all_of(std::begin(loop.last_state().brake_engaged), std::end(loop.last_state().brake_engaged),
                          [](bool b) { return b; }));
  safety.publish(cdpr_SAFETY_NORMAL, loop.last_state().cycle);
  ASSERT_TRUE(loop.answer(3, hold, 30s).reached);
  EXPECT_FALSE(loop.last_state().sto);
  EXPECT_TRUE(all_enabled(loop.last_state()));
  EXPECT_TRUE(group.stop_all().empty());
  EXPECT_FALSE(launch::process_alive(sim_pid));
}

}  // namespace
}  // namespace cdpr::integration
