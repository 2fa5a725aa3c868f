// The main job on an ordinary machine: the whole ROMP cell started by the launcher as `deploy/run`
// does (paced simulation, interactive: services restarted when they die), then
//   - cdpr-control stopped (SIGSTOP) for 50 ms: the cell waits, no safety stop;
//   - cdpr-control stopped for 1 s: the drives' 5-cycle command watchdog still trips on the drive
//     clock and cdpr-safety names the control service;
//   - each service but the simulator killed: the others stay up, the cause is named, the service is
//     back after its restart delay, a maintainer's reset lets `cdpr motion home` move again;
// and PacedSchedule, the wall-clock floor of the paced mode, against hand-computed schedules.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "cdpr/integration/dds_probe.hpp"
#include "cdpr/integration/launcher_process.hpp"
#include "cdpr/integration/test_environment.hpp"
#include "cdpr/integration/test_summary.hpp"
#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/sim/paced_schedule.hpp"
#include "idl/dds/drive.h"
#include "idl/dds/safety.h"
#include "idl/dds/service.h"

namespace cdpr::integration {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// --- PacedSchedule (pure) -------------------------------------------------------------------------

constexpr std::int64_t kMs = 1'000'000;

TEST(PacedSchedule, CyclesOnTimeKeepTheScheduleAndARealTimeFactorOfOne) {
  sim::PacedSchedule schedule({.period_ns = 2 * kMs, .catch_up_limit_ns = -1, .window_ns = 1000 * kMs}, 0);
  EXPECT_EQ(schedule.due_ns(), 0);
  for (int k = 0; k <= 500; ++k) {
    const std::int64_t now = k * 2 * kMs;
    ASSERT_EQ(schedule.due_ns(), now);
    const sim::PacedStart start = schedule.start_cycle(now);
    EXPECT_EQ(start.lateness_ns, 0);
    EXPECT_FALSE(start.shifted);
  }
  EXPECT_EQ(schedule.due_ns(), 501 * 2 * kMs);
  EXPECT_EQ(schedule.figures().cycles, 501u);
  EXPECT_EQ(schedule.figures().stalls, 0u);
  EXPECT_DOUBLE_EQ(schedule.figures().realtime_factor, 1.0);  // 500 periods in 1000 ms
  EXPECT_DOUBLE_EQ(schedule.figures().overall_realtime_factor, 1.0);
}

TEST(PacedSchedule, SmallLatenessIsCaughtUpAndAStallShiftsTheScheduleInsteadOfABurst) {
  sim::PacedSchedule schedule({.period_ns = 2 * kMs, .catch_up_limit_ns = -1, .window_ns = 1000 * kMs}, 0);
  (void)schedule.start_cycle(0);
  // 3 ms late (limit: two periods, 4 ms): caught up, the next cycle is still due at 4 ms.
  const sim::PacedStart late = schedule.start_cycle(5 * kMs);
  EXPECT_EQ(late.lateness_ns, 3 * kMs);
  EXPECT_FALSE(late.shifted);
  EXPECT_EQ(schedule.due_ns(), 4 * kMs);
  (void)schedule.start_cycle(5 * kMs);  // the catch-up cycle, 1 ms late
  EXPECT_EQ(schedule.due_ns(), 6 * kMs);
  // A 30 ms stall: the schedule restarts from the late start, one cycle per period afterwards.
  const sim::PacedStart stall = schedule.start_cycle(36 * kMs);
  EXPECT_EQ(stall.lateness_ns, 30 * kMs);
  EXPECT_TRUE(stall.shifted);
  EXPECT_EQ(schedule.due_ns(), 38 * kMs);
  EXPECT_EQ(schedule.figures().stalls, 1u);
  EXPECT_EQ(schedule.figures().longest_stall_ns, 30 * kMs);
  EXPECT_EQ(schedule.figures().stalled_ns, 30 * kMs);
  // A shorter second stall keeps the longest.
  (void)schedule.start_cycle(48 * kMs);
  EXPECT_EQ(schedule.figures().stalls, 2u);
  EXPECT_EQ(schedule.figures().longest_stall_ns, 30 * kMs);
  EXPECT_EQ(schedule.figures().stalled_ns, 40 * kMs);
}

TEST(PacedSchedule, TheRealTimeFactorCountsTheStallsOfItsWindow) {
  sim::PacedSchedule schedule({.period_ns = 2 * kMs, .catch_up_limit_ns = -1, .window_ns = 1000 * kMs}, 0);
  std::int64_t now = 0;
  // Cycles on time but for one 100 ms stall before cycle 250. The first window closes with cycle
  // 450 at 1000 ms of wall time: 450 periods (900 ms of drive time) in 1000 ms.
  for (int k = 0; k <= 500; ++k) {
    if (k == 250) now += 100 * kMs;
    (void)schedule.start_cycle(now);
    if (k == 450) {
      EXPECT_NEAR(schedule.figures().realtime_factor, 0.9, 1e-12);
    }
    now = schedule.due_ns();
  }
  EXPECT_EQ(schedule.figures().stalls, 1u);
  // Since the start: 500 periods in 1100 ms.
  EXPECT_NEAR(schedule.figures().overall_realtime_factor, 1000.0 / 1100.0, 1e-12);
}

// --- The whole cell -------------------------------------------------------------------------------

// The launcher as deploy/run starts it for an operator (no program: paced, services restarted).
struct InteractiveCell {
  explicit InteractiveCell(TestEnvironment& environment, std::vector<std::string> extra = {}, bool headless = true)
      : env(environment), group(env.group_options()), probe(env) {
    std::vector<std::string> arguments{"--run-dir", (env.log_directory() / "run").string()};
    if (headless) arguments.push_back("--headless");
    arguments.insert(arguments.end(), extra.begin(), extra.end());
    group.start(launcher_process(env, arguments));
  }

  // The cell is up and NORMAL (the launcher is READY once every service is; cdpr-safety resets
  // the power-on interlock itself).
  ::testing::AssertionResult wait_normal(std::chrono::seconds timeout) {
    const auto ready = group.wait_ready({"launcher"}, 120s);
    if (!ready) return ::testing::AssertionFailure() << "launcher not ready: " << ready.message;
    return wait_state(cdpr_SAFETY_NORMAL, timeout) ? ::testing::AssertionSuccess()
                                                   : ::testing::AssertionFailure() << "the cell never became NORMAL";
  }

  bool wait_state(cdpr_SafetyStateKind state, std::chrono::nanoseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      poll();
      if (have_safety && safety->state == state) return true;
      std::this_thread::sleep_for(5ms);
    }
    return false;
  }

  void poll() {
    if (safety_reader.take_latest(safety).count > 0) have_safety = true;
    cdpr_DriveState drive{};
    while (drive_reader.take_latest(drive).count > 0) {
      last_drive = drive;
      if (drive.sto && !first_sto_cycle) first_sto_cycle = drive.cycle;
    }
    cdpr_DriveCommand command{};
    while (command_reader.take_latest(command).count > 0) newest_command_cycle = std::max(newest_command_cycle, command.cycle);
    const auto statuses = status_reader.take_all(std::span(status_batch));
    for (std::size_t i = 0; i < statuses.count; ++i) {
      const cdpr_ServiceStatus& s = *status_batch[i];
      Status& st = services[std::string(dds::view(s.name))];
      st.pid = s.pid;
      st.state = static_cast<int>(s.state);
      st.stalls = s.stalls;
      st.longest_stall_ns = s.longest_stall_ns;
      st.realtime_factor = s.realtime_factor;
    }
  }

  std::vector<std::string> causes() const {
    std::vector<std::string> texts;
    if (!have_safety) return texts;
    for (std::uint32_t i = 0; i < safety->causes._length; ++i) texts.emplace_back(dds::view(safety->causes._buffer[i].text));
    return texts;
  }

  bool cause_names(std::string_view phrase) const {
    const auto texts = causes();
    return std::any_of(texts.begin(), texts.end(), [&](const std::string& t) { return t.find(phrase) != std::string::npos; });
  }

  // The cdpr tool against this cell: exit code and output.
  std::pair<int, std::string> cli(const std::string& name, std::vector<std::string> arguments) {
    launch::ProcessSpec spec;
    spec.name = name;
    spec.executable = binary_dir() / "services" / "tools" / "cdpr";
    arguments.insert(arguments.end(), {"--cell", "romp", "--domain", std::to_string(env.domain_id()), "--partition",
                                       env.partition()});
    spec.arguments = std::move(arguments);
    spec.environment = {"CDPR_CYCLONEDDS_CONFIG=" + cyclonedds_config().string()};
    spec.unset_environment = {"CYCLONEDDS_URI", "CDPR_DOMAIN", "CDPR_CELL"};
    group.start(spec);
    const int code = exit_code(group.wait_exit(name, 60s));
    return {code, read_text(group.info(name).stdout_log) + read_text(group.info(name).stderr_log)};
  }

  struct Status {
    int pid = 0;
    int state = 0;
    std::uint64_t stalls = 0;
    std::int64_t longest_stall_ns = 0;
    double realtime_factor = 0.0;
  };

  TestEnvironment& env;
  launch::ProcessGroup group;
  DdsProbe probe;
  dds::Reader<cdpr_SafetyState> safety_reader{probe.reader<cdpr_SafetyState>()};
  dds::Reader<cdpr_DriveState> drive_reader{probe.reader<cdpr_DriveState>(64)};
  dds::Reader<cdpr_DriveCommand> command_reader{probe.reader<cdpr_DriveCommand>(64)};
  dds::Reader<cdpr_ServiceStatus> status_reader{probe.reader<cdpr_ServiceStatus>()};
  std::array<dds::OwnedSample<cdpr_ServiceStatus>, 16> status_batch;
  dds::OwnedSample<cdpr_SafetyState> safety;
  bool have_safety = false;
  cdpr_DriveState last_drive{};
  std::optional<std::uint64_t> first_sto_cycle;
  std::uint64_t newest_command_cycle = 0;
  std::map<std::string, Status> services;
};

// SIGSTOP of `pid` for `duration`, then SIGCONT.
void pause_process(int pid, std::chrono::milliseconds duration) {
  ASSERT_EQ(::kill(pid, SIGSTOP), 0);
  std::this_thread::sleep_for(duration);
  ASSERT_EQ(::kill(pid, SIGCONT), 0);
}

TEST(PacedCell, AControlServiceStoppedFor50MsIsWaitedForWithoutAStop) {
  TestEnvironment env("romp");
  TestSummary summary;
  InteractiveCell cell(env);
  ASSERT_TRUE(cell.wait_normal(60s)) << cell.group.stderr_tail("launcher", 30);
  const int control = find_process("cdpr-control", env.partition());
  ASSERT_GT(control, 0);
  std::this_thread::sleep_for(1s);
  cell.poll();
  const std::uint64_t stalls_before = cell.services["sim"].stalls;
  cell.first_sto_cycle.reset();

  pause_process(control, 50ms);
  // Watch 3 s: no STO, still NORMAL, and the drives waited out the stop (a stall of >= 40 ms).
  const auto until = Clock::now() + 3s;
  bool stayed_normal = true;
  while (Clock::now() < until) {
    cell.poll();
    if (cell.have_safety && cell.safety->state != cdpr_SAFETY_NORMAL) stayed_normal = false;
    std::this_thread::sleep_for(5ms);
  }
  const InteractiveCell::Status sim = cell.services["sim"];
  summary["sim_stalls"] = sim.stalls;
  summary["longest_stall_ms"] = static_cast<double>(sim.longest_stall_ns) * 1e-6;
  summary["realtime_factor"] = sim.realtime_factor;
  EXPECT_TRUE(stayed_normal) << "causes: " << ::testing::PrintToString(cell.causes());
  EXPECT_FALSE(cell.first_sto_cycle.has_value()) << "STO at cycle " << cell.first_sto_cycle.value_or(0);
  EXPECT_GT(sim.stalls, stalls_before);
  EXPECT_GE(sim.longest_stall_ns, 40 * kMs);
  EXPECT_LT(sim.longest_stall_ns, 200 * kMs);  // the wait ended when control answered, within the bound
  EXPECT_GT(sim.realtime_factor, 0.0);
}

TEST(PacedCell, AControlServiceStoppedFor1SIsStillStoppedWithinTheCommandDeadline) {
  TestEnvironment env("romp");
  TestSummary summary;
  InteractiveCell cell(env);
  ASSERT_TRUE(cell.wait_normal(60s)) << cell.group.stderr_tail("launcher", 30);
  const int control = find_process("cdpr-control", env.partition());
  ASSERT_GT(control, 0);
  std::this_thread::sleep_for(500ms);
  cell.poll();
  cell.first_sto_cycle.reset();
  ASSERT_EQ(::kill(control, SIGSTOP), 0);
  // Every DriveState and DriveCommand of the second that follows (the probe's history is bounded).
  for (const auto until = Clock::now() + 1s; Clock::now() < until;) {
    cell.poll();
    std::this_thread::sleep_for(2ms);
  }
  const std::uint64_t last_answer = cell.newest_command_cycle;
  const bool stopped = cell.wait_state(cdpr_SAFETY_STOPPED, 5s);
  ASSERT_EQ(::kill(control, SIGCONT), 0);
  ASSERT_TRUE(stopped) << "causes: " << ::testing::PrintToString(cell.causes());
  ASSERT_TRUE(cell.first_sto_cycle.has_value());
  summary["last_answered_cycle"] = last_answer;
  summary["first_sto_cycle"] = *cell.first_sto_cycle;
  // The drive supervisor's bound (drive_supervisor.hpp): STO shows in DriveState c + 1 + 5 at the
  // latest after the newest command answering cycle c.
  EXPECT_LE(*cell.first_sto_cycle, last_answer + 1 + 5);
  EXPECT_GT(*cell.first_sto_cycle, last_answer);
  EXPECT_TRUE(cell.cause_names("The control service")) << ::testing::PrintToString(cell.causes());
}

TEST(PacedCell, AnInteractiveCellSurvivesEveryKilledServiceAndMovesAgainAfterAReset) {
  TestEnvironment env("romp");
  TestSummary summary;
  // Not headless: the gateway is part of the cell (its own restart is tested like the others).
  InteractiveCell cell(env, {"--port", std::to_string(20000 + env.domain_id() * 10 + 7)}, false);
  ASSERT_TRUE(cell.wait_normal(60s)) << cell.group.stderr_tail("launcher", 30);
  const std::map<std::string, std::string> phrases{{"control", "The control service"},
                                                   {"trajectory", "The trajectory service"},
                                                   {"estimation", "The estimation service"},
                                                   {"gateway", "The operator gateway"},
                                                   {"safety", ""}};
  for (const std::string name : {"control", "trajectory", "estimation", "gateway", "safety"}) {
    SCOPED_TRACE(name);
    const int victim = find_process("cdpr-" + name, env.partition());
    ASSERT_GT(victim, 0);
    std::map<std::string, int> others;
    for (const std::string other : {"sim", "control", "trajectory", "estimation", "safety", "gateway"}) {
      if (other != name) others[other] = find_process("cdpr-" + other, env.partition());
    }
    ASSERT_EQ(::kill(victim, SIGKILL), 0);
    // The cell stops with the cause named (a restarted cdpr-safety starts latched: power-on).
    ASSERT_TRUE(cell.wait_state(cdpr_SAFETY_STOPPED, 10s)) << ::testing::PrintToString(cell.causes());
    if (!phrases.at(name).empty()) {
      const auto named_until = Clock::now() + 5s;
      while (!cell.cause_names(phrases.at(name)) && Clock::now() < named_until) {
        cell.poll();
        std::this_thread::sleep_for(10ms);
      }
      EXPECT_TRUE(cell.cause_names(phrases.at(name))) << ::testing::PrintToString(cell.causes());
      const auto [code, text] = cell.cli("status-" + name, {"safety", "status"});
      EXPECT_EQ(code, 0) << text;
      EXPECT_NE(text.find(phrases.at(name)), std::string::npos) << text;
    }
    // Back within its restart delay (2 s) and its start-up.
    const auto back_until = Clock::now() + 30s;
    int replacement = -1;
    while (Clock::now() < back_until) {
      replacement = find_process("cdpr-" + name, env.partition());
      if (replacement > 0 && replacement != victim) break;
      std::this_thread::sleep_for(50ms);
    }
    ASSERT_GT(replacement, 0);
    EXPECT_NE(replacement, victim);
    // The others stayed up all along, and the launcher too.
    for (const auto& [other, pid] : others) EXPECT_TRUE(launch::process_alive(pid)) << other << " died";
    EXPECT_TRUE(cell.group.running("launcher")) << cell.group.stderr_tail("launcher", 30);
    // A maintainer's reset (once the new process answers), then home moves.
    const auto reset_until = Clock::now() + 30s;
    std::pair<int, std::string> reset{1, ""};
    while (Clock::now() < reset_until) {
      reset = cell.cli("reset-" + name + "-" + std::to_string(Clock::now().time_since_epoch().count()),
                       {"safety", "reset", "--operator", "maintainer"});
      if (reset.first == 0) break;
      std::this_thread::sleep_for(500ms);
    }
    ASSERT_EQ(reset.first, 0) << reset.second;
    ASSERT_TRUE(cell.wait_state(cdpr_SAFETY_NORMAL, 10s)) << ::testing::PrintToString(cell.causes());
    std::pair<int, std::string> home{1, ""};
    const auto home_until = Clock::now() + 20s;
    while (Clock::now() < home_until) {  // cdpr-trajectory refuses while the cell still comes to rest
      home = cell.cli("home-" + name + "-" + std::to_string(Clock::now().time_since_epoch().count()), {"motion", "home"});
      if (home.first == 0) break;
      std::this_thread::sleep_for(500ms);
    }
    EXPECT_EQ(home.first, 0) << home.second;
    summary[name] = {{"old_pid", victim}, {"new_pid", replacement}};
  }
  cell.group.kill("launcher", SIGINT);
  EXPECT_EQ(exit_code(cell.group.wait_exit("launcher", 60s)), 0) << cell.group.stderr_tail("launcher", 30);
}

}  // namespace
}  // namespace cdpr::integration
