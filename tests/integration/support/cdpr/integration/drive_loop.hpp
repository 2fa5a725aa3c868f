#pragma once
// DriveLoop: a minimal test-side controller and observer of cdpr-sim. It reads DriveState,
// CableTension and SimTruth (every cycle: deep reader histories) and, while answer() runs, answers
// each DriveState k with a DriveCommand{cycle = k} filled by a policy. In lockstep the sim then
// advances at once, so a test runs faster than real time and deterministically.
//
//   DriveLoop loop(probe);
//   ASSERT_TRUE(loop.wait_for_sim(kDiscoveryTimeout));
//   HoldPolicy hold(cell, loop.first_tension());           // feedforward + PD around q(0)
//   auto run = loop.answer(1000, hold, 60s);               // 1000 cycles answered
//   auto watch = loop.observe(50, 10s, [](const cdpr_DriveState& s) { return s.sto; });
//
// Every wait is bounded; results say whether the target was reached.

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "cdpr/integration/dds_probe.hpp"
#include "cdpr/model/cell_model.hpp"

namespace cdpr::integration {

// What the loop keeps of each DriveState.
struct DriveRecord {
  std::uint64_t cycle = 0;
  std::int64_t stamp_ns = 0;          // drive clock (cycle * period)
  std::int64_t source_time_ns = 0;    // [ns] DDS source time stamp: when the sim wrote it (wall clock)
  std::int64_t received_ns = 0;       // [ns] CLOCK_MONOTONIC when the test took it
  bool sto = false;
  bool all_brakes = false;            // every brake engaged
  bool any_brake = false;
  bool all_enabled = false;
  std::uint32_t fault_bits = 0;       // OR over the drives
  bool answered = false;              // the loop answered this cycle
};

// Extremes of the true tensions and pose seen in SimTruth.
struct TruthStats {
  std::uint64_t samples = 0;
  CableVector tension_min = CableVector::Constant(1e300);  // [N]
  CableVector tension_max = CableVector::Constant(-1e300); // [N]
  std::array<bool, kCableCount> ever_slack{};
  Vec3 position_min = Vec3::Constant(1e300);               // [m]
  Vec3 position_max = Vec3::Constant(-1e300);              // [m]
  void add(const cdpr_SimTruth& truth);
  [[nodiscard]] bool any_slack() const;
  [[nodiscard]] double max_excursion(const Vec3& from) const;  // [m] max |p - from| over the box of extremes
};

struct LoopResult {
  bool reached = false;          // cycle count or predicate reached before the timeout
  std::uint64_t answered = 0;    // commands written
  std::uint64_t last_cycle = 0;  // last DriveState cycle seen
};

class DriveLoop {
 public:
  // policy(state, command): fill command.torque and command.enable (cycle is set by the loop).
  using Policy = std::function<void(const cdpr_DriveState&, cdpr_DriveCommand&)>;
  using Predicate = std::function<bool(const cdpr_DriveState&)>;

  explicit DriveLoop(const DdsProbe& probe);

  // Waits for the sim: our DriveCommand writer matched and a first DriveState (and SimTruth, and
  // CableTension when the cell has sensors) received.
  [[nodiscard]] bool wait_for_sim(std::chrono::nanoseconds timeout, bool expect_tension = true);

  // Answers DriveStates with `policy` until `cycles` more were answered or `until` holds, then
  // waits for the DriveState that follows the last answer: on return the sim has stepped and, in
  // lockstep, waits for the answer to last_state(). A SimCommand / IoCommand / SafetyState written
  // and acknowledged now therefore applies to the step from last_state().cycle (deterministic).
  LoopResult answer(std::uint64_t cycles, const Policy& policy, std::chrono::nanoseconds timeout,
                    const Predicate& until = {});
  // Only watches (no command) until `cycles` more DriveStates arrived or `until` holds.
  LoopResult observe(std::uint64_t cycles, std::chrono::nanoseconds timeout, const Predicate& until = {});

  [[nodiscard]] const cdpr_DriveState& last_state() const noexcept { return last_state_; }
  [[nodiscard]] const cdpr_SimTruth& last_truth() const noexcept { return last_truth_; }
  [[nodiscard]] const cdpr_CableTension& last_tension() const noexcept { return last_tension_; }
  [[nodiscard]] const cdpr_SimTruth& first_truth() const noexcept { return first_truth_; }
  [[nodiscard]] const cdpr_CableTension& first_tension() const noexcept { return first_tension_; }
  [[nodiscard]] const std::vector<DriveRecord>& history() const noexcept { return history_; }
  [[nodiscard]] std::vector<cdpr_CableTension>& tension_history() noexcept { return tension_history_; }
  [[nodiscard]] const TruthStats& truth_stats() const noexcept { return truth_stats_; }
  void reset_truth_stats() { truth_stats_ = TruthStats{}; }
  // Cycle of the last DriveState answered (nullopt if none).
  [[nodiscard]] std::optional<std::uint64_t> last_answered() const noexcept { return last_answered_; }

 private:
  LoopResult loop(std::uint64_t cycles, const Policy* policy, std::chrono::nanoseconds timeout, const Predicate& until);
  void drain_side_topics();
  void settle(std::chrono::steady_clock::time_point deadline, LoopResult& result);
  void record(const cdpr_DriveState& state, const dds::SampleInfo& info);

  dds::Reader<cdpr_DriveState> states_;
  dds::Reader<cdpr_CableTension> tensions_;
  dds::Reader<cdpr_SimTruth> truths_;
  dds::Writer<cdpr_DriveCommand> commands_;
  cdpr_DriveState last_state_{};
  cdpr_SimTruth last_truth_{};
  cdpr_SimTruth first_truth_{};
  cdpr_CableTension last_tension_{};
  cdpr_CableTension first_tension_{};
  bool have_state_ = false;
  bool have_truth_ = false;
  bool have_tension_ = false;
  std::optional<std::uint64_t> last_answered_;
  std::vector<DriveRecord> history_;
  std::vector<cdpr_CableTension> tension_history_;
  TruthStats truth_stats_;
};

// Holding controller: tau = (r_w/N) t_0 + Kp (q_0 - q) - Kd qdot, enable = true, with t_0 the
// tensions of `tension` (e.g. DriveLoop::first_tension()) and q_0 the q of the first DriveState it
// answers. Gains default to the cell's PD gains.
class HoldPolicy {
 public:
  HoldPolicy(const CellModel& cell, const cdpr_CableTension& tension, std::optional<PdGains> gains = {});
  // Feedforward given directly [N·m].
  HoldPolicy(const CellModel& cell, const CableVector& feedforward, std::optional<PdGains> gains = {});
  void operator()(const cdpr_DriveState& state, cdpr_DriveCommand& command);
  [[nodiscard]] const CableVector& feedforward() const noexcept { return feedforward_; }

 private:
  CableVector feedforward_ = CableVector::Zero();  // [N·m]
  PdGains gains_;
  std::optional<CableVector> q0_;
};

}  // namespace cdpr::integration
