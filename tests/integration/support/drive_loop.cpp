#include "cdpr/integration/drive_loop.hpp"

#include <algorithm>
#include <array>

#include "cdpr/runtime/service/monotonic_clock.hpp"

namespace cdpr::integration {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::int32_t kHistoryDepth = 4096;  // samples per reader between two takes (8 s at 500 Hz)
constexpr std::size_t kBatch = 64;

}  // namespace

void TruthStats::add(const cdpr_SimTruth& truth) {
  ++samples;
  for (int i = 0; i < kCableCount; ++i) {
    tension_min(i) = std::min(tension_min(i), truth.tension[i]);
    tension_max(i) = std::max(tension_max(i), truth.tension[i]);
    ever_slack[static_cast<std::size_t>(i)] = ever_slack[static_cast<std::size_t>(i)] || truth.slack[i];
  }
  for (int a = 0; a < 3; ++a) {
    position_min(a) = std::min(position_min(a), truth.position[a]);
    position_max(a) = std::max(position_max(a), truth.position[a]);
  }
}

bool TruthStats::any_slack() const {
  return std::any_of(ever_slack.begin(), ever_slack.end(), [](bool b) { return b; });
}

double TruthStats::max_excursion(const Vec3& from) const {
  if (samples == 0) return 0.0;
  const Vec3 low = (position_min - from).cwiseAbs();
  const Vec3 high = (position_max - from).cwiseAbs();
  return low.cwiseMax(high).norm();
}

DriveLoop::DriveLoop(const DdsProbe& probe)
    : states_(probe.reader<cdpr_DriveState>(kHistoryDepth)),
      tensions_(probe.reader<cdpr_CableTension>(kHistoryDepth)),
      truths_(probe.reader<cdpr_SimTruth>(kHistoryDepth)),
      commands_(probe.writer<cdpr_DriveCommand>()) {}

void DriveLoop::drain_side_topics() {
  std::array<cdpr_SimTruth, kBatch> truths{};
  for (;;) {
    const auto result = truths_.take_all(truths);
    for (std::size_t i = 0; i < result.count; ++i) {
      if (!have_truth_) first_truth_ = truths[i];
      have_truth_ = true;
      last_truth_ = truths[i];
      truth_stats_.add(truths[i]);
    }
    if (result.count < truths.size()) break;
  }
  std::array<cdpr_CableTension, kBatch> tensions{};
  for (;;) {
    const auto result = tensions_.take_all(tensions);
    for (std::size_t i = 0; i < result.count; ++i) {
      if (!have_tension_) first_tension_ = tensions[i];
      have_tension_ = true;
      last_tension_ = tensions[i];
      tension_history_.push_back(tensions[i]);
    }
    if (result.count < tensions.size()) break;
  }
}

bool DriveLoop::wait_for_sim(std::chrono::nanoseconds timeout, bool expect_tension) {
  const auto deadline = Clock::now() + timeout;
  if (!commands_.wait_for_readers(1, timeout)) return false;
  while (Clock::now() < deadline) {
    const auto remaining = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - Clock::now());
    (void)loop(1, nullptr, std::min<std::chrono::nanoseconds>(remaining, std::chrono::milliseconds(200)), {});
    drain_side_topics();
    if (have_state_ && have_truth_ && (!expect_tension || have_tension_)) return true;
  }
  return false;
}

LoopResult DriveLoop::answer(std::uint64_t cycles, const Policy& policy, std::chrono::nanoseconds timeout,
                             const Predicate& until) {
  return loop(cycles, &policy, timeout, until);
}

LoopResult DriveLoop::observe(std::uint64_t cycles, std::chrono::nanoseconds timeout, const Predicate& until) {
  return loop(cycles, nullptr, timeout, until);
}

LoopResult DriveLoop::loop(std::uint64_t cycles, const Policy* policy, std::chrono::nanoseconds timeout,
                           const Predicate& until) {
  const auto deadline = Clock::now() + timeout;
  LoopResult result;
  std::uint64_t seen = 0;
  const auto answer_newest = [&] {
    if (policy == nullptr || !have_state_) return;
    const bool is_new = !last_answered_ || last_state_.cycle > *last_answered_;
    const bool repeat_zero = last_answered_ && *last_answered_ == 0 && last_state_.cycle == 0;
    if (!is_new && !repeat_zero) return;
    cdpr_DriveCommand command{};
    (*policy)(last_state_, command);
    command.cycle = last_state_.cycle;
    if (commands_.write(command) != dds::WriteResult::ok) return;
    if (is_new) {
      ++result.answered;
      if (!history_.empty() && history_.back().cycle == last_state_.cycle) history_.back().answered = true;
    }
    last_answered_ = last_state_.cycle;
  };
  answer_newest();  // a state seen before this call and not answered yet
  if (policy != nullptr && cycles > 0 && result.answered >= cycles) {
    result.reached = true;
    settle(deadline, result);
    return result;
  }
  std::array<cdpr_DriveState, kBatch> batch{};
  std::array<dds::SampleInfo, kBatch> infos{};
  while (Clock::now() < deadline) {
    const auto remaining = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - Clock::now());
    if (!states_.wait_for_data(std::min<std::chrono::nanoseconds>(remaining, std::chrono::milliseconds(50)))) {
      drain_side_topics();
      continue;
    }
    const auto taken = states_.take_all(batch, infos);
    drain_side_topics();
    bool matched = false;
    for (std::size_t i = 0; i < taken.count; ++i) {
      const cdpr_DriveState& s = batch[i];
      record(s, infos[i]);
      ++seen;
      result.last_cycle = s.cycle;
      if (until && !matched && until(s)) matched = true;
    }
    if (taken.count > 0) answer_newest();
    if (matched || (cycles > 0 && (policy != nullptr ? result.answered >= cycles : seen >= cycles))) {
      result.reached = true;
      if (policy != nullptr) settle(deadline, result);
      return result;
    }
  }
  return result;
}

void DriveLoop::settle(std::chrono::steady_clock::time_point deadline, LoopResult& result) {
  // Wait for the DriveState after the last answer: the sim has then stepped and waits for us.
  std::array<cdpr_DriveState, kBatch> batch{};
  std::array<dds::SampleInfo, kBatch> infos{};
  while (last_answered_ && last_state_.cycle <= *last_answered_ && Clock::now() < deadline) {
    const auto remaining = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - Clock::now());
    if (!states_.wait_for_data(std::min<std::chrono::nanoseconds>(remaining, std::chrono::milliseconds(50)))) continue;
    const auto taken = states_.take_all(batch, infos);
    for (std::size_t i = 0; i < taken.count; ++i) record(batch[i], infos[i]);
    if (taken.count > 0) result.last_cycle = last_state_.cycle;
  }
  drain_side_topics();
}

void DriveLoop::record(const cdpr_DriveState& s, const dds::SampleInfo& info) {
  DriveRecord record;
  record.cycle = s.cycle;
  record.stamp_ns = s.stamp_ns;
  record.source_time_ns = info.source_timestamp_ns;
  record.received_ns = runtime::monotonic_now_ns();
  record.sto = s.sto;
  record.all_brakes = std::all_of(std::begin(s.brake_engaged), std::end(s.brake_engaged), [](bool b) { return b; });
  record.any_brake = std::any_of(std::begin(s.brake_engaged), std::end(s.brake_engaged), [](bool b) { return b; });
  record.all_enabled = std::all_of(std::begin(s.enabled), std::end(s.enabled), [](bool b) { return b; });
  for (const std::uint32_t bits : s.drive_fault) record.fault_bits |= bits;
  history_.push_back(record);
  last_state_ = s;
  have_state_ = true;
}

HoldPolicy::HoldPolicy(const CellModel& cell, const cdpr_CableTension& tension, std::optional<PdGains> gains)
    : gains_(gains.value_or(cell.control.pd)) {
  for (int i = 0; i < kCableCount; ++i) {
    feedforward_(i) = cell.drives[static_cast<std::size_t>(i)].length_per_radian() * tension.t[i];
  }
}

HoldPolicy::HoldPolicy(const CellModel& cell, const CableVector& feedforward, std::optional<PdGains> gains)
    : feedforward_(feedforward), gains_(gains.value_or(cell.control.pd)) {}

void HoldPolicy::operator()(const cdpr_DriveState& state, cdpr_DriveCommand& command) {
  CableVector q;
  CableVector qdot;
  for (int i = 0; i < kCableCount; ++i) {
    q(i) = state.q[i];
    qdot(i) = state.qdot[i];
  }
  if (!q0_) q0_ = q;
  const CableVector torque = feedforward_ + gains_.kp * (*q0_ - q) - gains_.kd * qdot;
  for (int i = 0; i < kCableCount; ++i) command.torque[i] = torque(i);
  command.enable = true;
}

}  // namespace cdpr::integration
