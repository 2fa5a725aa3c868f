// cdpr-sim in realtime mode keeps the cell rate: the mean period of DriveState over 2 s, from the
// DDS source time stamps of the sim's writes, is within 2 % of 2 ms. The jitter tails go into the
// JSON summary (no assertion: the machine is shared).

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

double percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const auto index = static_cast<std::size_t>(std::llround(fraction * static_cast<double>(values.size() - 1)));
  return values[index];
}

TEST(SimRealtime, KeepsTheCellRateOverTwoSeconds) {
  TestSummary summary;
  const CellModel& cell = test::cell("romp");
  TestEnvironment env("romp");
  launch::ProcessGroup group(env.group_options());
  const pid_t sim_pid = group.start(sim_process(env, {.mode = "realtime"}));
  const auto ready = group.wait_ready({"sim"}, kReadyTimeout);
  ASSERT_TRUE(ready) << ready.message;
  DdsProbe probe(env);
  DriveLoop loop(probe);
  ASSERT_TRUE(loop.wait_for_sim(kDiscoveryTimeout));
  HoldPolicy hold(cell, loop.first_tension());
  const std::size_t begin = loop.history().size();
  // Answer like a controller for 2 s of wall-clock time (1000 cycles nominal).
  (void)loop.answer(0, hold, 2s);
  const std::vector<DriveRecord> records(loop.history().begin() + static_cast<std::ptrdiff_t>(begin), loop.history().end());
  ASSERT_GT(records.size(), 100U);
  const DriveRecord& first = records.front();
  const DriveRecord& last = records.back();
  ASSERT_GT(last.cycle, first.cycle);
  const double cycles = static_cast<double>(last.cycle - first.cycle);
  const double mean_period = static_cast<double>(last.source_time_ns - first.source_time_ns) / cycles;  // [ns]
  EXPECT_NEAR(mean_period, 2e6, 0.02 * 2e6) << "mean period " << mean_period << " ns over " << cycles << " cycles";
  // Stamps are the drive clock: cycle * period.
  EXPECT_EQ(last.stamp_ns, static_cast<std::int64_t>(last.cycle) * 2'000'000);

  std::vector<double> intervals;  // [us] between consecutive cycles (sim write times)
  std::uint64_t lost = 0;
  for (std::size_t k = 1; k < records.size(); ++k) {
    if (records[k].cycle == records[k - 1].cycle + 1) {
      intervals.push_back(static_cast<double>(records[k].source_time_ns - records[k - 1].source_time_ns) / 1e3);
    } else {
      ++lost;
    }
  }
  std::uint64_t sto_cycles = 0;
  for (const auto& r : records) sto_cycles += r.sto ? 1 : 0;
  const auto status = group.last_status("sim");
  summary["mean_period_us"] = mean_period / 1e3;
  summary["cycles"] = cycles;
  summary["samples"] = records.size();
  summary["samples_not_consecutive"] = lost;
  summary["interval_us"] = {{"p50", percentile(intervals, 0.5)},
                            {"p99", percentile(intervals, 0.99)},
                            {"p999", percentile(intervals, 0.999)},
                            {"max", intervals.empty() ? 0.0 : *std::max_element(intervals.begin(), intervals.end())},
                            {"min", intervals.empty() ? 0.0 : *std::min_element(intervals.begin(), intervals.end())}};
  summary["commands_answered_by_test"] = loop.last_answered().value_or(0);
  summary["cycles_with_sto"] = sto_cycles;
  if (status) summary["sim_state"] = std::string(runtime::to_string(status->state));
  EXPECT_TRUE(group.stop_all().empty());
  EXPECT_FALSE(launch::process_alive(sim_pid));
}

}  // namespace
}  // namespace cdpr::integration
