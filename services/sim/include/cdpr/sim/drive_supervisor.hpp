#pragma once
// DriveSupervisor: the enable / STO / watchdog logic of the simulated drives, one decision per
// drive cycle, as a pure state machine (no DDS, no clock of its own).
//
//   DISABLED --(fresh command, enable, safety ok)--> ENABLED --(enable = false)--> DISABLED
//      ^                                                 |
//      |                 any trip (see below) ----------+----> TRIPPED (STO, latched)
//      +--(causes cleared, fresh command with enable = false answering a cycle >= the trip)--+
//
// Trips (STO + brake; the plant engages the brakes cell.stop.brake_delay after STO):
//  - command watchdog: once a first DriveCommand has been received, the newest command answers a
//    cycle c with k - c >= command_deadline_cycles at the step from cycle k (counted on the drive
//    clock: at most command_deadline_cycles - 1 consecutive unanswered cycles are driven with the
//    held command; the DriveState of cycle c + 1 + command_deadline_cycles shows STO at the latest);
//  - SafetyState STOPPED or FAULT (a commanded STO) while enabled;
//  - SafetyState stale after having been seen once: older than safety_deadline on the wall clock
//    AND older than safety_deadline_cycles on the drive clock (both must agree, so that neither a
//    lockstep run faster than real time nor a slow one trips falsely; in realtime they coincide);
//  - with require_safety, no SafetyState seen yet: STO is reported and the drives cannot enable.
// Without require_safety (the library default, for tests that run the drives without cdpr-safety;
// deploy/run and compose pass --require-safety): only the command watchdog applies until a
// SafetyState is seen.
// STO is also reported (not latched) while DISABLED and safety does not allow motion.
// Recovery from TRIPPED needs an enable edge: a fresh enable = false, then enable = true.

#include <chrono>
#include <cstdint>
#include <optional>

namespace cdpr::sim {

enum class SafetyPermission : std::uint8_t {
  kNormal,    // SAFETY_NORMAL
  kStopping,  // SAFETY_STOPPING: SS1 deceleration, torque still needed
  kStop,      // SAFETY_STOPPED / SAFETY_FAULT: STO + brake
};

enum class DriveMode : std::uint8_t { kDisabled, kEnabled, kTripped };

enum class TripCause : std::uint8_t {
  kNone,
  kCommandWatchdog,  // DriveCommand missed its deadline
  kSafetyWatchdog,   // SafetyState missed its deadline
  kSafetyStop,       // SafetyState STOPPED / FAULT
  kSafetyMissing,    // require_safety and no SafetyState seen
};

[[nodiscard]] const char* to_string(DriveMode mode) noexcept;
[[nodiscard]] const char* to_string(TripCause cause) noexcept;

struct DriveSupervisorOptions {
  std::uint64_t command_deadline_cycles = 5;                      // [cycles] kDriveDeadlineCycles
  std::chrono::nanoseconds safety_deadline{std::chrono::milliseconds(100)};  // wall clock
  std::uint64_t safety_deadline_cycles = 50;                      // [cycles] same at the cell rate
  bool require_safety = false;
};

struct CommandSample {
  std::uint64_t cycle = 0;  // DriveState cycle the newest command answers (<= the current cycle)
  bool enable = false;
};

struct SafetySample {
  SafetyPermission permission = SafetyPermission::kNormal;
  std::int64_t received_ns = 0;       // [ns] CLOCK_MONOTONIC when it was taken
  std::uint64_t received_cycle = 0;   // drive cycle when it was taken
};

struct DriveSupervisorInput {
  std::uint64_t cycle = 0;                 // cycle k the plant steps from
  std::int64_t now_ns = 0;                 // [ns] CLOCK_MONOTONIC now
  std::optional<CommandSample> command;    // newest DriveCommand received, if any ever
  std::optional<SafetySample> safety;      // newest SafetyState received, if any ever
};

struct DriveSupervisorOutput {
  DriveMode mode = DriveMode::kDisabled;
  bool enable = false;          // drives follow the command torque this cycle
  bool sto = false;             // safe torque off this cycle
  TripCause cause = TripCause::kNone;   // latched cause while TRIPPED
  std::uint32_t fault_bits = 0;         // DRIVE_FAULT_COMMAND_WATCHDOG / _SAFETY_WATCHDOG
  bool command_fresh = false;   // a command answered one of the last command_deadline_cycles cycles
  bool safety_ok = false;       // safety allows motion (or is not required and never seen)
  bool tripped_now = false;     // this update tripped
};

class DriveSupervisor {
 public:
  explicit DriveSupervisor(const DriveSupervisorOptions& options = {}) : options_(options) {}

  // One decision; noexcept and allocation-free.
  const DriveSupervisorOutput& update(const DriveSupervisorInput& input) noexcept;

  [[nodiscard]] const DriveSupervisorOutput& output() const noexcept { return output_; }
  [[nodiscard]] std::uint64_t trip_cycle() const noexcept { return trip_cycle_; }
  [[nodiscard]] std::uint64_t trips() const noexcept { return trips_; }
  [[nodiscard]] bool armed() const noexcept { return armed_; }
  [[nodiscard]] const DriveSupervisorOptions& options() const noexcept { return options_; }

 private:
  void trip(TripCause cause, std::uint64_t cycle) noexcept;

  DriveSupervisorOptions options_;
  DriveSupervisorOutput output_;
  DriveMode mode_ = DriveMode::kDisabled;
  TripCause cause_ = TripCause::kNone;
  std::uint64_t trip_cycle_ = 0;
  std::uint64_t trips_ = 0;
  bool armed_ = false;
};

}  // namespace cdpr::sim
