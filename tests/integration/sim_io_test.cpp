// IoCommand -> IoState (transient-local) on ROMP: magnets switch, a late joiner sees the current
// state, and energised magnets touching a plate pick it (SimTruth labels the carried plate).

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

// Waits for an IoState of unit 0 satisfying `condition`; returns the last one seen.
template <class Condition>
std::optional<cdpr_IoState> wait_io(dds::Reader<cdpr_IoState>& reader, DriveLoop& loop, HoldPolicy* hold,
                                    Condition condition, std::chrono::nanoseconds timeout = 20s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::optional<cdpr_IoState> last;
  while (std::chrono::steady_clock::now() < deadline) {
    cdpr_IoState state{};
    if (reader.take_latest(state).count > 0) last = state;
    if (last && condition(*last)) return last;
    if (hold != nullptr) {
      (void)loop.answer(1, *hold, 1s);  // keep the lockstep sim going
    } else {
      std::this_thread::sleep_for(5ms);
    }
  }
  return last;
}

cdpr_IoCommand magnets(bool on, std::uint64_t id) {
  cdpr_IoCommand command{};
  command.request_id = id;
  command.apply_mask = cdpr_IO_APPLY_MAGNETS;
  command.magnet_count = 5;
  for (int k = 0; k < 5; ++k) command.magnet_on[k] = on;
  return command;
}

TEST(SimIo, MagnetCommandsAreReflectedInIoStateForLateJoinersToo) {
  TestSummary summary;
  const CellModel& cell = test::cell("romp");
  TestEnvironment env("romp");
  launch::ProcessGroup group(env.group_options());
  const pid_t sim_pid = group.start(sim_process(env, {.mode = "lockstep"}));
  const auto ready = group.wait_ready({"sim"}, kReadyTimeout);
  ASSERT_TRUE(ready) << ready.message;
  DdsProbe probe(env);
  auto io_states = probe.reader<cdpr_IoState>();
  auto io_commands = probe.writer<cdpr_IoCommand>();
  DriveLoop loop(probe);
  ASSERT_TRUE(loop.wait_for_sim(kDiscoveryTimeout));
  HoldPolicy hold(cell, loop.first_tension());

  // The start state (transient-local): 5 magnets, all off.
  const auto initial = wait_io(io_states, loop, &hold, [](const cdpr_IoState&) { return true; });
  ASSERT_TRUE(initial.has_value());
  EXPECT_EQ(initial->unit, 0U);
  EXPECT_EQ(initial->magnet_count, 5U);
  EXPECT_TRUE(std::none_of(std::begin(initial->magnet_on), std::end(initial->magnet_on), [](bool b) { return b; }));

  ASSERT_TRUE(io_commands.wait_for_readers(1, kDiscoveryTimeout));
  ASSERT_EQ(io_commands.write(magnets(true, 1)), dds::WriteResult::ok);
  const auto on = wait_io(io_states, loop, &hold, [](const cdpr_IoState& s) {
    return std::all_of(s.magnet_on, s.magnet_on + 5, [](bool b) { return b; });
  });
  ASSERT_TRUE(on.has_value());
  EXPECT_TRUE(std::all_of(on->magnet_on, on->magnet_on + 5, [](bool b) { return b; }));
  EXPECT_TRUE(std::none_of(on->magnet_holding, on->magnet_holding + 5, [](bool b) { return b; }));  // nothing under them at home
  EXPECT_FALSE(on->water_jet_on);

  // A reader created now gets the current state at once.
  auto late = probe.reader<cdpr_IoState>();
  const auto late_state = wait_io(late, loop, nullptr, [](const cdpr_IoState&) { return true; }, 10s);
  ASSERT_TRUE(late_state.has_value());
  EXPECT_TRUE(std::all_of(late_state->magnet_on, late_state->magnet_on + 5, [](bool b) { return b; }));

  ASSERT_EQ(io_commands.write(magnets(false, 2)), dds::WriteResult::ok);
  const auto off = wait_io(io_states, loop, &hold, [](const cdpr_IoState& s) {
    return std::none_of(s.magnet_on, s.magnet_on + 5, [](bool b) { return b; });
  });
  ASSERT_TRUE(off.has_value());
  EXPECT_TRUE(std::none_of(off->magnet_on, off->magnet_on + 5, [](bool b) { return b; }));
  summary["io_cycles"] = {{"on", on->cycle}, {"off", off->cycle}};
  EXPECT_TRUE(group.stop_all().empty());
  EXPECT_FALSE(launch::process_alive(sim_pid));
}

TEST(SimIo, EnergisedMagnetsOverAPlatePickIt) {
  TestSummary summary;
  const CellModel& cell = test::cell("romp");
  TestEnvironment env("romp");
  launch::ProcessGroup group(env.group_options());
  // At A = (-0.3, -1.4, 1.0) the magnet faces (z_p = -0.5) touch the top of plate M1 (z = 0.5).
  const pid_t sim_pid = group.start(sim_process(env, {.mode = "lockstep", .start_pose = "-0.3,-1.4,1.0,0,0,0"}));
  const auto ready = group.wait_ready({"sim"}, kReadyTimeout);
  ASSERT_TRUE(ready) << ready.message;
  DdsProbe probe(env);
  auto io_states = probe.reader<cdpr_IoState>();
  auto io_commands = probe.writer<cdpr_IoCommand>();
  DriveLoop loop(probe);
  ASSERT_TRUE(loop.wait_for_sim(kDiscoveryTimeout));
  EXPECT_NEAR(loop.first_truth().position[2], 1.0, 1e-9);
  EXPECT_EQ(loop.first_truth().attached_plate_id[0], '\0');
  HoldPolicy hold(cell, loop.first_tension());
  ASSERT_TRUE(io_commands.wait_for_readers(1, kDiscoveryTimeout));
  ASSERT_EQ(io_commands.write(magnets(true, 1)), dds::WriteResult::ok);
  const auto holding = wait_io(io_states, loop, &hold, [](const cdpr_IoState& s) {
    return std::any_of(s.magnet_holding, s.magnet_holding + 5, [](bool b) { return b; });
  });
  ASSERT_TRUE(holding.has_value());
  EXPECT_TRUE(std::any_of(holding->magnet_holding, holding->magnet_holding + 5, [](bool b) { return b; }));
  ASSERT_TRUE(loop.answer(5, hold, 10s).reached);
  EXPECT_STREQ(loop.last_truth().attached_plate_id, "M1");
  EXPECT_NEAR(loop.last_truth().payload_mass, 122.0, 1e-9);
  summary["picked_at_cycle"] = holding->cycle;
  summary["payload_mass_kg"] = loop.last_truth().payload_mass;
  EXPECT_TRUE(group.stop_all().empty());
  EXPECT_FALSE(launch::process_alive(sim_pid));
}

}  // namespace
}  // namespace cdpr::integration
