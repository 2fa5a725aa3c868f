// cdpr-safety as a real process with cdpr-sim (lockstep, --require-safety) and cdpr-control (ROMP,
// PCE-PD with the platform mass known): startup interlock and reset, operator e-stops in both
// categories, the loss of the control service, a cable break, and the `cdpr safety` CLI.
// cdpr-safety supervises drives and control only (--services drives,control): no trajectory,
// estimation or gateway runs in these tests.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cdpr/integration/dds_probe.hpp"
#include "cdpr/integration/drive_loop.hpp"
#include "cdpr/integration/test_environment.hpp"
#include "cdpr/integration/test_summary.hpp"
#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/safety/safety_cause.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr::integration {
namespace {

using namespace std::chrono_literals;

Vec3 position_of(const cdpr_SimTruth& truth) { return {truth.position[0], truth.position[1], truth.position[2]}; }

bool all_brakes(const cdpr_DriveState& s) {
  return std::all_of(std::begin(s.brake_engaged), std::end(s.brake_engaged), [](bool b) { return b; });
}
bool all_enabled(const cdpr_DriveState& s) {
  return !s.sto && std::all_of(std::begin(s.enabled), std::end(s.enabled), [](bool b) { return b; });
}

struct CauseRecord {
  cdpr_SafetyCauseCode code = cdpr_SAFETY_CAUSE_OTHER;
  cdpr_StopCategory category = cdpr_STOP_CATEGORY_NONE;
  std::string text;
  std::uint64_t cycle = 0;
  bool active = false;
};

struct StateRecord {
  std::uint64_t seq = 0;
  std::uint64_t cycle = 0;
  cdpr_SafetyStateKind state = cdpr_SAFETY_STOPPED;
  cdpr_StopCategory category = cdpr_STOP_CATEGORY_NONE;
  bool latched = false;
  bool reset_allowed = false;
  std::vector<CauseRecord> causes;
  [[nodiscard]] const CauseRecord* find(cdpr_SafetyCauseCode code) const {
    for (const auto& c : causes) {
      if (c.code == code) return &c;
    }
    return nullptr;
  }
};

// The test's view of cdpr-safety: every SafetyState, the answers in its ServiceStatus, requests.
class SafetyClient {
 public:
  explicit SafetyClient(const DdsProbe& probe)
      : states_(probe.reader<cdpr_SafetyState>(4096)),  // one per cycle in lockstep: 8 s at 500 Hz
        statuses_(probe.reader<cdpr_ServiceStatus>(16)),
        requests_(probe.writer<cdpr_SafetyRequest>()) {}

  void poll() {
    for (;;) {
      const dds::TakeResult r = states_.take_all(state_batch_);
      for (std::size_t k = 0; k < r.count; ++k) {
        const cdpr_SafetyState& s = *state_batch_[k];
        StateRecord rec;
        rec.seq = s.seq;
        rec.cycle = s.cycle;
        rec.state = s.state;
        rec.category = s.stop_category;
        rec.latched = s.latched;
        rec.reset_allowed = s.reset_allowed;
        for (std::uint32_t i = 0; i < s.causes._length; ++i) {
          const cdpr_SafetyCause& c = s.causes._buffer[i];
          rec.causes.push_back({c.code, c.category, c.text != nullptr ? c.text : "", c.cycle, c.active});
        }
        if (!latest_ || latest_->state != rec.state) transitions_.push_back(rec);
        latest_ = std::move(rec);
      }
      if (r.count < state_batch_.size()) break;
    }
    for (;;) {
      const dds::TakeResult r = statuses_.take_all(status_batch_);
      for (std::size_t k = 0; k < r.count; ++k) {
        const cdpr_ServiceStatus& st = *status_batch_[k];
        if (st.name != nullptr && std::string(st.name) == "safety" && st.message != nullptr) message_ = st.message;
      }
      if (r.count < status_batch_.size()) break;
    }
  }
  bool wait_for_safety() { return requests_.wait_for_readers(1, kDiscoveryTimeout); }
  std::uint64_t request(cdpr_SafetyRequestKind kind, const std::string& who,
                        cdpr_StopCategory category = cdpr_STOP_CATEGORY_NONE) {
    cdpr_SafetyRequest r{};
    r.request_id = ++next_id_;
    r.kind = kind;
    std::string reason = "integration test";
    r.operator_id = const_cast<char*>(who.c_str());
    r.category = category;
    r.reason = reason.data();
    (void)requests_.write(r);
    (void)requests_.wait_for_acknowledgments(kDiscoveryTimeout);
    return r.request_id;
  }
  // The answer of request `id` once cdpr-safety published it, else empty.
  [[nodiscard]] std::string answer(std::uint64_t id) const {
    const std::string prefix = "request " + std::to_string(id) + " ";
    return message_.rfind(prefix, 0) == 0 ? message_ : std::string();
  }
  [[nodiscard]] const std::optional<StateRecord>& latest() const { return latest_; }
  [[nodiscard]] const std::vector<StateRecord>& transitions() const { return transitions_; }
  [[nodiscard]] bool in(cdpr_SafetyStateKind state) const { return latest_ && latest_->state == state; }

 private:
  dds::Reader<cdpr_SafetyState> states_;
  dds::Reader<cdpr_ServiceStatus> statuses_;
  dds::Writer<cdpr_SafetyRequest> requests_;
  std::array<dds::OwnedSample<cdpr_SafetyState>, 16> state_batch_;
  std::array<dds::OwnedSample<cdpr_ServiceStatus>, 16> status_batch_;
  std::optional<StateRecord> latest_;
  std::vector<StateRecord> transitions_;
  std::string message_;
  std::uint64_t next_id_ = 1000;
};

// sim + control + safety on ROMP, the probe, the loop and the safety client.
class SafetyCell {
 public:
  explicit SafetyCell(std::vector<std::string> safety_args = {})
      : cell_(test::cell("romp")), env_("romp"), group_(env_.group_options()) {
    // The sim waits for every cycle's SafetyState (cdpr-safety publishes each one), so the
    // supervision never lags the drive clock however loaded the machine is.
    group_.start(sim_process(env_, {.mode = "lockstep",
                                    .lockstep_timeout_ms = 200,
                                    .require_safety = true,
                                    .extra = {"--lockstep-follow", "safety"}}));
    group_.start(env_.service("control", {"--architecture", "PCE", "--known-mass", std::to_string(cell_.platform.mass)}));
    std::vector<std::string> args{"--services", "drives,control", "--heartbeat-cycles", "1"};
    args.insert(args.end(), safety_args.begin(), safety_args.end());
    group_.start(env_.service("safety", args));
  }
  ::testing::AssertionResult start() {
    const auto ready = group_.wait_ready({"sim", "control", "safety"}, kReadyTimeout);
    if (!ready) return ::testing::AssertionFailure() << ready.message;
    probe_.emplace(env_);
    loop_.emplace(*probe_);
    safety_.emplace(*probe_);
    if (!loop_->wait_for_sim(kDiscoveryTimeout, cell_.force_sensors.present)) {
      return ::testing::AssertionFailure() << "no DriveState from the sim";
    }
    if (!safety_->wait_for_safety()) return ::testing::AssertionFailure() << "cdpr-safety does not read SafetyRequest";
    return ::testing::AssertionSuccess();
  }
  // Observes until `done` holds (checked on every DriveState after polling safety), at most
  // `cycles` DriveStates or 120 s. True if `done` held.
  template <class Done>
  bool until(std::uint64_t cycles, Done done) {
    bool matched = false;
    (void)loop_->observe(cycles, 120s, [&](const cdpr_DriveState& s) {
      safety_->poll();
      matched = matched || done(s);
      return matched;
    });
    return matched;
  }
  // Requests and waits for the answer (bounded); returns it ("" = none).
  std::string request(cdpr_SafetyRequestKind kind, const std::string& who,
                      cdpr_StopCategory category = cdpr_STOP_CATEGORY_NONE) {
    const std::uint64_t id = safety_->request(kind, who, category);
    std::string text;
    (void)until(20000, [&](const cdpr_DriveState&) {
      text = safety_->answer(id);
      return !text.empty();
    });
    return text;
  }
  // Power-on to NORMAL with the drives enabled (reset retried while inputs are missing).
  // `enabled` (optional): receives whether the drives came back enabled; without it they must.
  ::testing::AssertionResult reset_to_normal(const std::string& who, bool* enabled = nullptr) {
    for (int attempt = 0; attempt < 20; ++attempt) {
      const std::string text = request(cdpr_SAFETY_REQUEST_RESET, who);
      if (text.find("accepted") != std::string::npos) {
        if (!until(2000, [&](const cdpr_DriveState&) { return safety_->in(cdpr_SAFETY_NORMAL); })) {
          return ::testing::AssertionFailure() << "reset accepted but no NORMAL SafetyState";
        }
        const bool on = until(2000, [](const cdpr_DriveState& s) { return all_enabled(s); });
        if (enabled != nullptr) {
          *enabled = on;
        } else if (!on) {
          return ::testing::AssertionFailure() << "NORMAL but the drives are not enabled";
        }
        return ::testing::AssertionSuccess();
      }
      if (text.find("not present yet") == std::string::npos) {
        return ::testing::AssertionFailure() << "reset answer: '" << text << "'";
      }
      (void)loop_->observe(50, 30s);
    }
    return ::testing::AssertionFailure() << "reset never accepted";
  }

  const CellModel& cell() const { return cell_; }
  TestEnvironment& env() { return env_; }
  launch::ProcessGroup& group() { return group_; }
  DdsProbe& probe() { return *probe_; }
  DriveLoop& loop() { return *loop_; }
  SafetyClient& safety() { return *safety_; }

 private:
  const CellModel& cell_;
  TestEnvironment env_;
  launch::ProcessGroup group_;
  std::optional<DdsProbe> probe_;
  std::optional<DriveLoop> loop_;
  std::optional<SafetyClient> safety_;
};

// The last cycle before the first gap of at least `gap_ns` between DriveStates (source time stamps)
// after `from`; `from` when there is none.
std::uint64_t last_cycle_before_gap(const DriveLoop& loop, std::uint64_t from, std::int64_t gap_ns) {
  const auto& h = loop.history();
  for (std::size_t i = 1; i < h.size(); ++i) {
    if (h[i].cycle > from && h[i - 1].cycle >= from && h[i].source_time_ns - h[i - 1].source_time_ns >= gap_ns) {
      return h[i - 1].cycle;
    }
  }
  return from;
}

// The first cycle after `from` whose DriveState satisfies `pred` (the loop's history holds every
// cycle it took), if any.
template <class Pred>
std::optional<std::uint64_t> first_cycle_after(const DriveLoop& loop, std::uint64_t from, Pred pred) {
  for (const DriveRecord& r : loop.history()) {
    if (r.cycle > from && pred(r)) return r.cycle;
  }
  return std::nullopt;
}

void add_tensions(TestSummary& summary, const std::string& key, const TruthStats& stats) {
  summary[key + "_tension_min"] = stats.tension_min.minCoeff();
  summary[key + "_tension_max"] = stats.tension_max.maxCoeff();
}

TEST(SafetyService, StartsStoppedAndResetEnablesTheDrivesAndHoldsThePlatform) {
  TestSummary summary;
  SafetyCell c;
  ASSERT_TRUE(c.start());
  // Power-on: STOPPED, "reset required", the drives in STO.
  ASSERT_TRUE(c.until(2000, [&](const cdpr_DriveState&) { return c.safety().latest().has_value(); }));
  const StateRecord first = *c.safety().latest();
  EXPECT_EQ(first.state, cdpr_SAFETY_STOPPED);
  EXPECT_TRUE(first.latched);
  const CauseRecord* startup = first.find(cdpr_SAFETY_CAUSE_OTHER);
  ASSERT_NE(startup, nullptr);
  EXPECT_NE(startup->text.find("reset is required"), std::string::npos) << startup->text;
  (void)c.loop().observe(50, 60s);
  EXPECT_TRUE(c.loop().last_state().sto) << "drives must stay in STO before the reset";
  summary["cause"] = startup->text;

  // A reset without operator is refused.
  const std::string nobody = c.request(cdpr_SAFETY_REQUEST_RESET, "");
  EXPECT_NE(nobody.find("refused: no operator named"), std::string::npos) << nobody;

  ASSERT_TRUE(c.reset_to_normal("alice"));
  const Vec3 start = position_of(c.loop().last_truth());
  c.loop().reset_truth_stats();
  ASSERT_TRUE(c.loop().observe(500, 120s).reached);
  const TruthStats hold = c.loop().truth_stats();
  EXPECT_TRUE(all_enabled(c.loop().last_state()));
  EXPECT_TRUE(c.safety().in(cdpr_SAFETY_NORMAL));
  EXPECT_FALSE(hold.any_slack());
  // Bound of the control start from the brakes (cdpr-control's transient, not the supervision's).
  EXPECT_LT(hold.max_excursion(start), 0.03) << "[m] platform moved while held";
  EXPECT_LE(hold.tension_max.maxCoeff(), c.cell().tension.max);
  summary["hold_travel_m"] = hold.max_excursion(start);
  add_tensions(summary, "hold", hold);
  summary.add_truth("hold", hold, start);
}

TEST(SafetyService, StoEstopBrakesAtOnce) {
  TestSummary summary;
  SafetyCell c;
  ASSERT_TRUE(c.start());
  ASSERT_TRUE(c.reset_to_normal("alice"));
  ASSERT_TRUE(c.loop().observe(250, 120s).reached);

  const Vec3 start = position_of(c.loop().last_truth());
  const std::uint64_t fault_cycle = c.loop().last_state().cycle;
  c.loop().reset_truth_stats();
  const std::string answer = c.request(cdpr_SAFETY_REQUEST_EMERGENCY_STOP, "bob", cdpr_STOP_CATEGORY_STO);
  EXPECT_NE(answer.find("accepted"), std::string::npos) << answer;
  ASSERT_TRUE(c.until(1000, [](const cdpr_DriveState& s) { return s.sto && all_brakes(s); }))
      << "no STO and brakes after the e-stop";
  // The cycles the drives reported them first (the test may take the samples later).
  const std::optional<std::uint64_t> first_sto =
      first_cycle_after(c.loop(), fault_cycle, [](const DriveRecord& r) { return r.sto; });
  const std::optional<std::uint64_t> first_brakes =
      first_cycle_after(c.loop(), fault_cycle, [](const DriveRecord& r) { return r.all_brakes; });
  ASSERT_TRUE(first_sto && first_brakes) << "STO / brakes not in the drive history";
  const std::uint64_t sto_cycle = *first_sto;
  const std::uint64_t brake_cycle = *first_brakes;
  ASSERT_TRUE(c.until(500, [&](const cdpr_DriveState&) { return c.safety().in(cdpr_SAFETY_STOPPED); }));
  const StateRecord stopped = *c.safety().latest();
  EXPECT_EQ(stopped.category, cdpr_STOP_CATEGORY_STO);
  const CauseRecord* estop = stopped.find(cdpr_SAFETY_CAUSE_EMERGENCY_STOP);
  ASSERT_NE(estop, nullptr);
  EXPECT_NE(estop->text.find("bob"), std::string::npos) << estop->text;
  (void)c.loop().observe(150, 60s);  // settles on the brakes
  const TruthStats stop = c.loop().truth_stats();
  // The request is answered between drive cycles: count from the cycle the cause was raised.
  const std::uint64_t raised = std::max(estop->cycle, fault_cycle);
  // STO within a few cycles, then the cell's brake delay (ROMP 50 ms = 25 cycles).
  const auto brake_delay_cycles = static_cast<std::uint64_t>(std::ceil(c.cell().stop.brake_delay * c.cell().control.rate));
  EXPECT_LE(sto_cycle - raised, 10U) << "STO at cycle " << sto_cycle << ", e-stop at " << raised;
  EXPECT_LE(brake_cycle - raised, brake_delay_cycles + 10) << "brakes at cycle " << brake_cycle << ", e-stop at " << raised;
  summary["fault_to_sto_cycles"] = sto_cycle - raised;
  summary["brake_delay_cycles"] = brake_delay_cycles;
  EXPECT_LT(stop.max_excursion(start), 0.02) << "[m] travel after the STO";
  EXPECT_FALSE(stop.any_slack());
  summary["cause"] = estop->text;
  summary["fault_to_brakes_cycles"] = brake_cycle - raised;
  summary["travel_after_fault_m"] = stop.max_excursion(start);
  add_tensions(summary, "stop", stop);
  summary.add_truth("stop", stop, start);
}

// After an STO e-stop on the brakes: a reset without an operator is refused, one with an operator
// re-enables the drives without a jump.
TEST(SafetyService, ResetAfterAnStoEstopNeedsAnOperatorAndIsBumpless) {
  TestSummary summary;
  SafetyCell c;
  ASSERT_TRUE(c.start());
  ASSERT_TRUE(c.reset_to_normal("alice"));
  ASSERT_TRUE(c.loop().observe(250, 120s).reached);
  const std::string answer = c.request(cdpr_SAFETY_REQUEST_EMERGENCY_STOP, "bob", cdpr_STOP_CATEGORY_STO);
  EXPECT_NE(answer.find("accepted"), std::string::npos) << answer;
  ASSERT_TRUE(c.until(1000, [](const cdpr_DriveState& s) { return s.sto && all_brakes(s); }));
  (void)c.loop().observe(150, 60s);  // settles on the brakes

  // Refused without an operator, then accepted; drives re-enabled without a jump.
  const std::string refused = c.request(cdpr_SAFETY_REQUEST_RESET, "");
  EXPECT_NE(refused.find("refused"), std::string::npos) << refused;
  (void)c.loop().observe(20, 30s);
  c.safety().poll();
  EXPECT_TRUE(c.safety().in(cdpr_SAFETY_STOPPED));
  summary["refused_reset"] = refused;
  const Vec3 before_reset = position_of(c.loop().last_truth());
  c.loop().reset_truth_stats();
  // cdpr-control keeps the drives disabled while they report STO; once the sim sees NORMAL the trip
  // clears and control restarts from the measured pose: the drives must come back enabled.
  ASSERT_TRUE(c.reset_to_normal("alice"));
  ASSERT_TRUE(c.loop().observe(500, 120s).reached);
  const TruthStats resumed = c.loop().truth_stats();
  EXPECT_TRUE(c.safety().in(cdpr_SAFETY_NORMAL));
  EXPECT_TRUE(all_enabled(c.loop().last_state()));
  EXPECT_LT(resumed.max_excursion(before_reset), 0.03) << "[m] jump after the reset";
  EXPECT_FALSE(resumed.any_slack());
  EXPECT_LE(resumed.tension_max.maxCoeff(), c.cell().tension.max);
  summary["jump_after_reset_m"] = resumed.max_excursion(before_reset);
  add_tensions(summary, "resumed", resumed);
}

TEST(SafetyService, Ss1EstopStopsAfterTheWindow) {
  TestSummary summary;
  SafetyCell c;
  ASSERT_TRUE(c.start());
  ASSERT_TRUE(c.reset_to_normal("alice"));
  ASSERT_TRUE(c.loop().observe(250, 120s).reached);
  const Vec3 start = position_of(c.loop().last_truth());
  c.loop().reset_truth_stats();
  const std::size_t seen_before = c.safety().transitions().size();
  const std::string answer = c.request(cdpr_SAFETY_REQUEST_EMERGENCY_STOP, "bob", cdpr_STOP_CATEGORY_SS1);
  EXPECT_NE(answer.find("accepted"), std::string::npos) << answer;
  ASSERT_TRUE(c.until(5000, [&](const cdpr_DriveState&) { return c.safety().in(cdpr_SAFETY_STOPPED); }));
  // The first STOPPING and the following STOPPED state as published (the test may take them later;
  // every SafetyState is kept).
  std::optional<StateRecord> first_stopping;
  std::optional<StateRecord> first_stopped;
  const auto& transitions = c.safety().transitions();
  for (std::size_t i = seen_before; i < transitions.size(); ++i) {
    if (!first_stopping && transitions[i].state == cdpr_SAFETY_STOPPING) first_stopping = transitions[i];
    if (first_stopping && !first_stopped && transitions[i].state == cdpr_SAFETY_STOPPED) first_stopped = transitions[i];
  }
  ASSERT_TRUE(first_stopping) << "no STOPPING state after the SS1 e-stop";
  ASSERT_TRUE(first_stopped) << "no STOPPED state after STOPPING";
  const StateRecord stopping = *first_stopping;
  const StateRecord stopped = *first_stopped;
  EXPECT_EQ(stopping.category, cdpr_STOP_CATEGORY_SS1);
  // SS1: the drives stay enabled while STOPPING (the sim applies a SafetyState at the next step).
  std::size_t enabled_cycles = 0;
  std::size_t stopping_records = 0;
  for (const DriveRecord& r : c.loop().history()) {
    if (r.cycle > stopping.cycle + 1 && r.cycle <= stopped.cycle) {
      ++stopping_records;
      if (r.all_enabled) ++enabled_cycles;
    }
  }
  EXPECT_GT(stopping_records, 0u);
  EXPECT_EQ(enabled_cycles, stopping_records) << "SS1: the drives stay enabled while STOPPING";
  ASSERT_TRUE(c.until(1000, [](const cdpr_DriveState& s) { return all_brakes(s); }));
  const std::optional<std::uint64_t> first_brakes =
      first_cycle_after(c.loop(), stopped.cycle, [](const DriveRecord& r) { return r.all_brakes; });
  ASSERT_TRUE(first_brakes);
  const std::uint64_t brake_cycle = *first_brakes;
  (void)c.loop().observe(100, 60s);
  const TruthStats stop = c.loop().truth_stats();
  const auto window_cycles = static_cast<std::uint64_t>(c.cell().stop.window * c.cell().control.rate);
  const std::uint64_t stopping_cycles = stopped.cycle - stopping.cycle;
  EXPECT_GE(stopping_cycles + 2, window_cycles) << "STOPPED before the SS1 window";
  EXPECT_LE(stopping_cycles, window_cycles + 60) << "SS1 window overrun";
  EXPECT_EQ(stopped.category, cdpr_STOP_CATEGORY_SS1);
  EXPECT_EQ(stopped.find(cdpr_SAFETY_CAUSE_OTHER), nullptr) << "no stop-timeout escalation expected";
  EXPECT_LT(stop.max_excursion(start), 0.01);
  EXPECT_FALSE(stop.any_slack());
  const CauseRecord* estop = stopped.find(cdpr_SAFETY_CAUSE_EMERGENCY_STOP);
  ASSERT_NE(estop, nullptr);
  summary["cause"] = estop->text;
  summary["stopping_cycles"] = stopping_cycles;
  summary["window_cycles"] = window_cycles;
  summary["fault_to_brakes_cycles"] = brake_cycle - estop->cycle;
  summary["stopped_to_brakes_cycles"] = brake_cycle - stopped.cycle;
  summary["travel_after_fault_m"] = stop.max_excursion(start);
  add_tensions(summary, "stop", stop);
}

TEST(SafetyService, KilledControlIsReportedAndStops) {
  TestSummary summary;
  SafetyCell c;
  ASSERT_TRUE(c.start());
  ASSERT_TRUE(c.reset_to_normal("alice"));
  ASSERT_TRUE(c.loop().observe(250, 120s).reached);
  const Vec3 start = position_of(c.loop().last_truth());
  const std::uint64_t kill_cycle = c.loop().last_state().cycle;
  c.loop().reset_truth_stats();
  ASSERT_TRUE(c.group().kill("control", SIGKILL));
  const std::uint64_t kill_seen_cycle = kill_cycle;
  const CauseRecord* lost = nullptr;
  ASSERT_TRUE(c.until(3000, [&](const cdpr_DriveState&) {
    if (!c.safety().latest()) return false;
    for (const auto& cause : c.safety().latest()->causes) {
      const bool kind = cause.code == cdpr_SAFETY_CAUSE_SERVICE_LOST || cause.code == cdpr_SAFETY_CAUSE_DEADLINE_MISSED;
      const bool names = cause.text.find("control") != std::string::npos ||
                         cause.text.find("DriveCommand") != std::string::npos;
      if (kind && names) {
        lost = &cause;
        return true;
      }
    }
    return false;
  })) << "no SERVICE_LOST / DEADLINE_MISSED cause naming control or DriveCommand";
  const CauseRecord cause = *lost;
  // The sim runs on freely until the kill lands: the last cycle control answered is the one before
  // the first lockstep wait (>= 100 ms between two DriveStates on the sim's clock).
  const std::uint64_t last_answered = last_cycle_before_gap(c.loop(), kill_seen_cycle, 100'000'000);
  const std::uint64_t detect_cycles = cause.cycle - last_answered;
  EXPECT_LE(detect_cycles * 1000 / static_cast<std::uint64_t>(c.cell().control.rate), 200U)
      << "detected " << detect_cycles << " cycles after the kill";
  ASSERT_TRUE(c.until(1000, [&](const cdpr_DriveState&) { return c.safety().in(cdpr_SAFETY_STOPPED); }));
  ASSERT_TRUE(c.until(1000, [](const cdpr_DriveState& s) { return all_brakes(s); }));
  const std::uint64_t brake_cycle = c.loop().last_state().cycle;
  (void)c.loop().observe(100, 60s);
  const TruthStats stop = c.loop().truth_stats();
  EXPECT_FALSE(stop.any_slack());
  EXPECT_LT(stop.max_excursion(start), 0.01);
  // Reset refused while the cause is present.
  const std::string refused = c.request(cdpr_SAFETY_REQUEST_RESET, "alice");
  EXPECT_NE(refused.find("refused"), std::string::npos) << refused;
  summary["cause"] = cause.text;
  summary["detect_cycles_after_kill"] = detect_cycles;
  summary["last_cycle_answered_by_control"] = last_answered;
  summary["fault_to_brakes_cycles"] = brake_cycle - last_answered;
  summary["travel_after_fault_m"] = stop.max_excursion(start);
  summary["refused_reset"] = refused;
  add_tensions(summary, "stop", stop);
}

TEST(SafetyService, CableBreakIsACableFailure) {
  TestSummary summary;
  SafetyCell c;
  ASSERT_TRUE(c.start());
  ASSERT_TRUE(c.reset_to_normal("alice"));
  ASSERT_TRUE(c.loop().observe(250, 120s).reached);
  auto sim_commands = c.probe().writer<cdpr_SimCommand>();
  ASSERT_TRUE(sim_commands.wait_for_readers(1, kDiscoveryTimeout));
  const Vec3 start = position_of(c.loop().last_truth());
  const std::uint64_t fault_cycle = c.loop().last_state().cycle;
  c.loop().reset_truth_stats();
  cdpr_SimCommand command{};
  command.request_id = 1;
  command.fault = cdpr_SIM_FAULT_CABLE_BREAK;
  command.index = 2;
  ASSERT_EQ(sim_commands.write(command), dds::WriteResult::ok);
  ASSERT_TRUE(c.until(2000, [&](const cdpr_DriveState&) {
    return c.safety().latest() && c.safety().latest()->find(cdpr_SAFETY_CAUSE_CABLE_FAILURE) != nullptr;
  })) << "no CABLE_FAILURE cause";
  const CauseRecord failure = *c.safety().latest()->find(cdpr_SAFETY_CAUSE_CABLE_FAILURE);
  EXPECT_NE(failure.text.find("Cable 3"), std::string::npos) << failure.text;
  EXPECT_EQ(failure.category, cdpr_STOP_CATEGORY_STO);
  ASSERT_TRUE(c.until(1000, [&](const cdpr_DriveState&) { return c.safety().in(cdpr_SAFETY_STOPPED); }));
  ASSERT_TRUE(c.until(1000, [](const cdpr_DriveState& s) { return all_brakes(s); }));
  const std::uint64_t brake_cycle = c.loop().last_state().cycle;
  (void)c.loop().observe(200, 60s);
  const TruthStats stop = c.loop().truth_stats();
  const std::string refused = c.request(cdpr_SAFETY_REQUEST_RESET, "alice");
  EXPECT_NE(refused.find("refused"), std::string::npos) << "reset with a broken cable: " << refused;
  summary["cause"] = failure.text;
  summary["detect_cycles"] = failure.cycle - fault_cycle;
  summary["fault_to_brakes_cycles"] = brake_cycle - fault_cycle;
  summary["travel_after_fault_m"] = stop.max_excursion(start);
  summary["refused_reset"] = refused;
  add_tensions(summary, "stop", stop);
}

struct CliResult {
  int exit_code = -1;
  std::string out;
};

CliResult run_cli(SafetyCell& c, const std::string& arguments) {
  const std::filesystem::path exe = binary_dir() / "services" / "tools" / "cdpr";
  const std::string command = "env -u CYCLONEDDS_URI -u CDPR_DOMAIN CDPR_CYCLONEDDS_CONFIG=" + cyclonedds_config().string() +
                              " " + exe.string() + " safety " + arguments + " --cell romp --domain " +
                              std::to_string(c.env().domain_id()) + " --partition " + c.env().partition() +
                              " --timeout-ms 20000 2>&1";
  CliResult result;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 512> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe) != nullptr) result.out += buffer.data();
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

TEST(SafetyService, CliRoundTrip) {
  if (!std::filesystem::exists(binary_dir() / "services" / "tools" / "cdpr")) GTEST_SKIP() << "cdpr tool not built";
  TestSummary summary;
  SafetyCell c;
  ASSERT_TRUE(c.start());
  ASSERT_TRUE(c.until(2000, [&](const cdpr_DriveState&) { return c.safety().latest().has_value(); }));
  // The drive clock runs by itself (control answers); the CLI talks to cdpr-safety directly.
  const CliResult status = run_cli(c, "status --json");
  ASSERT_EQ(status.exit_code, 0) << status.out;
  EXPECT_NE(status.out.find("\"STOPPED\""), std::string::npos) << status.out;

  const CliResult usage = run_cli(c, "reset");
  EXPECT_EQ(usage.exit_code, 2) << usage.out;

  CliResult reset;
  for (int attempt = 0; attempt < 10; ++attempt) {  // inputs may still be arriving
    reset = run_cli(c, "reset --operator carol");
    if (reset.exit_code == 0 || reset.out.find("not present yet") == std::string::npos) break;
    (void)c.loop().observe(100, 30s);
  }
  ASSERT_EQ(reset.exit_code, 0) << reset.out;
  EXPECT_NE(reset.out.find("NORMAL"), std::string::npos) << reset.out;

  const CliResult estop = run_cli(c, "estop --category sto --reason cli-test --operator dave");
  ASSERT_EQ(estop.exit_code, 0) << estop.out;
  EXPECT_NE(estop.out.find("STOPPED"), std::string::npos) << estop.out;
  EXPECT_NE(estop.out.find("EMERGENCY_STOP"), std::string::npos) << estop.out;
  EXPECT_NE(estop.out.find("dave"), std::string::npos) << estop.out;

  // A reset refused while a cause is present: the control service is gone.
  ASSERT_TRUE(c.group().kill("control", SIGKILL));
  ASSERT_TRUE(c.until(3000, [&](const cdpr_DriveState&) {
    return c.safety().latest() && c.safety().latest()->find(cdpr_SAFETY_CAUSE_DEADLINE_MISSED) != nullptr;
  }));
  const CliResult refused = run_cli(c, "reset --operator carol");
  EXPECT_EQ(refused.exit_code, 1) << refused.out;
  EXPECT_NE(refused.out.find("refused"), std::string::npos) << refused.out;
  const CliResult human = run_cli(c, "status");
  EXPECT_EQ(human.exit_code, 0) << human.out;
  EXPECT_NE(human.out.find("DEADLINE_MISSED"), std::string::npos) << human.out;
  summary["status_json"] = status.out;
  summary["reset"] = reset.out;
  summary["estop"] = estop.out;
  summary["refused"] = refused.out;
  summary["status_after_kill"] = human.out;
}

}  // namespace
}  // namespace cdpr::integration
