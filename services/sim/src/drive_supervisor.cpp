#include "cdpr/sim/drive_supervisor.hpp"

#include "idl/dds/drive.h"

namespace cdpr::sim {

const char* to_string(DriveMode mode) noexcept {
  switch (mode) {
    case DriveMode::kDisabled: return "disabled";
    case DriveMode::kEnabled: return "enabled";
    case DriveMode::kTripped: return "tripped (STO)";
  }
  return "unknown";
}

const char* to_string(TripCause cause) noexcept {
  switch (cause) {
    case TripCause::kNone: return "none";
    case TripCause::kCommandWatchdog: return "DriveCommand missed its deadline";
    case TripCause::kSafetyWatchdog: return "SafetyState missed its deadline";
    case TripCause::kSafetyStop: return "SafetyState requests STO";
    case TripCause::kSafetyMissing: return "no SafetyState yet (--require-safety)";
  }
  return "unknown";
}

void DriveSupervisor::trip(TripCause cause, std::uint64_t cycle) noexcept {
  if (mode_ == DriveMode::kTripped) return;  // the first cause stays latched
  mode_ = DriveMode::kTripped;
  cause_ = cause;
  trip_cycle_ = cycle;
  ++trips_;
  output_.tripped_now = true;
}

const DriveSupervisorOutput& DriveSupervisor::update(const DriveSupervisorInput& input) noexcept {
  output_.tripped_now = false;
  const std::uint64_t k = input.cycle;
  if (input.command) armed_ = true;
  const bool command_fresh =
      input.command && input.command->cycle <= k && k - input.command->cycle < options_.command_deadline_cycles;

  bool safety_stale = false;
  bool safety_ok = !options_.require_safety;
  TripCause safety_cause = TripCause::kSafetyMissing;
  if (input.safety) {
    const SafetySample& s = *input.safety;
    const bool wall_stale = input.now_ns - s.received_ns > options_.safety_deadline.count();
    const bool drive_stale = k > s.received_cycle && k - s.received_cycle > options_.safety_deadline_cycles;
    safety_stale = wall_stale && drive_stale;
    safety_ok = !safety_stale && s.permission != SafetyPermission::kStop;
    safety_cause = safety_stale ? TripCause::kSafetyWatchdog : TripCause::kSafetyStop;
  }

  if (armed_ && !command_fresh) trip(TripCause::kCommandWatchdog, k);
  if (!safety_ok && mode_ == DriveMode::kEnabled) trip(safety_cause, k);

  switch (mode_) {
    case DriveMode::kTripped:
      if (command_fresh && safety_ok && input.command->cycle >= trip_cycle_ && !input.command->enable) {
        mode_ = DriveMode::kDisabled;
        cause_ = TripCause::kNone;
      }
      break;
    case DriveMode::kDisabled:
      if (command_fresh && input.command->enable && safety_ok) mode_ = DriveMode::kEnabled;
      break;
    case DriveMode::kEnabled:
      if (!input.command->enable) mode_ = DriveMode::kDisabled;
      break;
  }

  std::uint32_t bits = 0;
  if (armed_ && !command_fresh) bits |= cdpr_DRIVE_FAULT_COMMAND_WATCHDOG;
  if (safety_stale) bits |= cdpr_DRIVE_FAULT_SAFETY_WATCHDOG;
  if (mode_ == DriveMode::kTripped) {
    if (cause_ == TripCause::kCommandWatchdog) bits |= cdpr_DRIVE_FAULT_COMMAND_WATCHDOG;
    if (cause_ == TripCause::kSafetyWatchdog) bits |= cdpr_DRIVE_FAULT_SAFETY_WATCHDOG;
  }

  output_.mode = mode_;
  output_.enable = mode_ == DriveMode::kEnabled;
  output_.sto = mode_ == DriveMode::kTripped || !safety_ok;
  output_.cause = mode_ == DriveMode::kTripped ? cause_ : TripCause::kNone;
  output_.fault_bits = bits;
  output_.command_fresh = command_fresh;
  output_.safety_ok = safety_ok;
  return output_;
}

}  // namespace cdpr::sim
