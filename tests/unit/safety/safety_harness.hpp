#pragma once
// A healthy cell for the safety tests: every topic fresh, every service alive, drives enabled and
// moving, tensions at the calibration pre-tensions, platform at home. Tests break one thing.
#include <gtest/gtest.h>

#include <algorithm>
#include <optional>
#include <string>

#include "cdpr/safety/safety_state_machine.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr::test {

// Category the cell file gives to `code` (rules, else the default category).
inline SafetyStopCategory cell_category(const CellModel& cell, const std::string& code) {
  for (const auto& [cause, category] : cell.stop.categories) {
    if (cause == code) {
      return to_safety_category(category);
    }
  }
  return to_safety_category(cell.stop.default_category);
}

struct SafetyHarness {
  static constexpr std::int64_t kStamp0 = 1'000'000'000'000;  // [ns] arbitrary drive stamp origin
  static constexpr std::uint64_t kCycle0 = 7000;

  explicit SafetyHarness(const std::string& cell_name)
      : SafetyHarness(test::cell(cell_name), SafetyOptions::from_cell(test::cell(cell_name))) {}
  SafetyHarness(const CellModel& c, const SafetyOptions& options)
      : cell(c), period_ns(static_cast<std::int64_t>(1e9 / c.control.rate)), machine(c, options) {
    in.cycle = kCycle0;
    in.stamp_ns = kStamp0;
    in.drives.enabled.fill(true);
    in.drives.brake_engaged.fill(false);
    in.drives.sto = false;
    in.drives.motor_speed.setConstant(10.0);  // [rad/s] moving: cable speed > 5 mm/s on both cells
    TensionInput t;
    t.t = c.calibration_tensions;
    t.status.fill(TensionStatus::kOk);
    t.from_sensors = c.force_sensors.present;
    in.tensions = t;
    PoseEstimateInput pe;
    pe.pose = c.home;
    pe.valid = true;
    in.pose_estimate = pe;
    SetpointInput sp;
    sp.pose = c.home;
    in.setpoint = sp;
    PayloadInput pl;
    pl.mass = c.platform.mass;
    pl.payload_mass = 0.0;
    pl.valid = true;
    in.payload = pl;
    for (auto& s : in.services) {
      s.alive = true;
    }
    in.tda_feasible = true;
    refresh_topics();
  }

  void refresh_topics() {
    for (std::size_t i = 0; i < kSafetyTopicCount; ++i) {
      if (!muted[i]) {
        in.topics[i].last_seen_ns = in.stamp_ns;
      }
    }
    if (in.pose_estimate) {
      in.pose_estimate->stamp_ns = in.stamp_ns;
    }
  }

  // One update at the current cycle; requests are consumed.
  SafetyUpdateStatus update() {
    const SafetyUpdateStatus s = machine.update(in, out);
    in.requests = {};
    return s;
  }
  // Advance one drive cycle and update.
  SafetyUpdateStatus step() {
    ++in.cycle;
    in.stamp_ns += period_ns;
    refresh_topics();
    return update();
  }
  void steps(int n) {
    for (int k = 0; k < n; ++k) {
      (void)step();
    }
  }
  // From power-up to NORMAL: first update (startup interlock), then a reset by "alice".
  void start() {
    (void)update();
    ASSERT_EQ(out.state, SafetyStateKind::kStopped);
    (void)step();
    in.requests.reset = ResetRequest{OperatorName("alice")};
    (void)step();
    ASSERT_EQ(out.reset_result, ResetResult::kAccepted);
    ASSERT_EQ(out.state, SafetyStateKind::kNormal);
    // Arm the slack alarm (drives powered for slack_arming_delay).
    steps(static_cast<int>(machine.options().slack_arming_delay * cell.control.rate) + 2);
    ASSERT_EQ(out.state, SafetyStateKind::kNormal) << describe(out.causes[0]);
  }
  void stop_moving() { in.drives.motor_speed.setZero(); }

  [[nodiscard]] const SafetyCause* find(SafetyCauseCode code) const {
    for (std::size_t i = 0; i < out.cause_count; ++i) {
      if (out.causes[i].code == code) {
        return &out.causes[i];
      }
    }
    return nullptr;
  }
  [[nodiscard]] int count(SafetyCauseCode code) const {
    return static_cast<int>(std::count_if(out.causes.begin(), out.causes.begin() + static_cast<long>(out.cause_count),
                                          [code](const SafetyCause& c) { return c.code == code; }));
  }

  const CellModel& cell;
  std::int64_t period_ns;
  SafetyStateMachine machine;
  SafetyInput in;
  SafetyOutput out;
  std::array<bool, kSafetyTopicCount> muted{};
};

}  // namespace cdpr::test
