#pragma once
// The vocabulary of the safety supervision (docs/design/architecture.md "Safety chain", idl/dds/safety.idl):
// state, stop category, drive action, the typed cause record and its words for the operator.
//
// Every enumeration that has an IDL twin mirrors it 1:1 in the same order, so the DDS wrapper
// converts with a static_cast (SafetyStateKind <-> cdpr_SafetyStateKind, SafetyStopCategory <->
// cdpr_StopCategory, SafetyCauseCode <-> cdpr_SafetyCauseCode); the static_asserts of the wrapper
// should check the counts (kSafetyCauseCodeCount == 14).
//
// Text policy: the per-cycle update stores only typed data in a SafetyCause (code, subject, value,
// limit, stamps, operator name in a fixed char buffer); the sentence for the operator is produced
// on demand by describe(), outside the per-cycle update (the publisher calls it when it fills
// SafetyState.causes[i].text). describe(cause, buffer) writes into a caller buffer with
// std::snprintf and does not allocate; describe(cause) returns a std::string (non-real-time).

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "cdpr/model/cell_model.hpp"

namespace cdpr {

inline constexpr std::size_t kMaxSafetyCauses = 32;  // idl/dds/common.idl MAX_SAFETY_CAUSES
inline constexpr std::size_t kOperatorNameCapacity = 32;  // SHORT_NAME_LENGTH 31 + NUL

// SafetyState.state (idl SafetyStateKind).
enum class SafetyStateKind : std::uint8_t {
  kNormal,    // no cause listed; motion allowed
  kStopping,  // SS1 deceleration in progress
  kStopped,   // at rest, STO + brakes
  kFault,     // the supervision itself failed (non-finite input, clock backwards); as STOPPED
};

// idl StopCategory. Severity: kSto > kSs1 > kNone (not the numeric order).
enum class SafetyStopCategory : std::uint8_t {
  kNone,  // no stop
  kSto,   // category 0: STO + brake at once
  kSs1,   // category 1: controlled deceleration within the window, then STO + brake
};
[[nodiscard]] constexpr SafetyStopCategory to_safety_category(StopCategory c) {
  return c == StopCategory::kSto ? SafetyStopCategory::kSto : SafetyStopCategory::kSs1;
}
[[nodiscard]] constexpr int severity(SafetyStopCategory c) {
  return c == SafetyStopCategory::kSto ? 2 : (c == SafetyStopCategory::kSs1 ? 1 : 0);
}
[[nodiscard]] constexpr SafetyStopCategory most_severe(SafetyStopCategory a, SafetyStopCategory b) {
  return severity(a) >= severity(b) ? a : b;
}

// What the drives must do now (carried to drives and control through SafetyState).
enum class DriveAction : std::uint8_t {
  kRun,            // normal operation
  kSs1Decelerate,  // follow the emergency deceleration (trajectory) with the drives enabled
  kStoBrake,       // safe torque off and brakes
};

// idl SafetyCauseCode, same order.
enum class SafetyCauseCode : std::uint8_t {
  kEmergencyStop,   // operator e-stop
  kServiceLost,     // liveliness of a service lost or the service reports FAULT
  kDeadlineMissed,  // a supervised topic missed its deadline
  kTensionLow,      // slack: tension under the slack alarm while the drives hold the cable
  kTensionHigh,     // tension over the trip limit
  kSpeed,           // platform linear or angular speed over the safely limited speed
  kWorkspace,       // platform centre outside the workspace box
  kPayload,         // payload over the limit or over the active magnets' capacity
  kCableFailure,    // sudden tension loss
  kTdaInfeasible,   // tension distribution infeasible (ControlStatus.tda_feasible false)
  kDriveFault,      // DriveState.drive_fault non-zero
  kSensorFault,     // force sensor fault
  kPoseEstimate,    // forward kinematics invalid for longer than the tolerance
  kOther,           // startup interlock, stop timeout, internal fault (see OtherReason)
};
inline constexpr std::size_t kSafetyCauseCodeCount = 14;

// Supervised topics (deadline causes). Subject of kDeadlineMissed.
enum class SafetyTopic : std::uint8_t {
  kDriveState,
  kDriveCommand,
  kPlatformSetpoint,
  kCableTension,
  kPayloadEstimate,
  kTeleopCommand,  // supervised only while teleop is active
  kPoseEstimate,
  kControlStatus,
};
inline constexpr std::size_t kSafetyTopicCount = 8;

// Supervised services (liveliness). Subject of kServiceLost.
enum class SafetyService : std::uint8_t { kDrives, kControl, kTrajectory, kEstimation, kGateway };
inline constexpr std::size_t kSafetyServiceCount = 5;

// Where a pose / speed value came from. Subject of kWorkspace and kSpeed.
enum class MotionSource : std::uint8_t { kPoseEstimate, kSetpoint };

// Subject of kOther. Always category STO (not configurable).
enum class OtherReason : std::uint8_t {
  kStartup,          // restart interlock: a reset is needed after the supervisor starts
  kStopTimeout,      // the SS1 did not reach rest within window + margin: escalated to STO
  kNonFiniteInput,   // an input value is NaN or infinite (state FAULT)
  kClockBackwards,   // cycle or stamp went backwards (state FAULT)
  kCauseListFull,    // more causes than kMaxSafetyCauses: the rest is not listed
};

// Subject of kPayload.
enum class PayloadCheck : std::uint8_t { kPayloadLimit, kMagnetCapacity };

// Which input a non-finite value was found in (value of kNonFiniteInput, for the text).
enum class InputField : std::uint8_t {
  kMotorSpeed, kTension, kPoseEstimate, kSetpoint, kPayload,
};

// Operator id in a fixed buffer (no allocation); longer names are truncated to 31 characters.
struct OperatorName {
  std::array<char, kOperatorNameCapacity> text{};
  OperatorName() = default;
  OperatorName(std::string_view name) { assign(name); }  // NOLINT: implicit from a string
  void assign(std::string_view name);
  [[nodiscard]] std::string_view view() const;
  [[nodiscard]] bool empty() const { return text[0] == '\0'; }
};

// One listed cause. Typed data only; words by describe().
// Field meaning by code (units):
//   kEmergencyStop  operator = who; category requested or the cell's operator stop
//   kServiceLost    service; value = 1 if the service reported FAULT, 0 if its liveliness was lost
//   kDeadlineMissed topic; value = age [s] (drive time) when raised, limit = deadline [s];
//                   value < 0: the middleware reported the missed deadline (no drive time exists)
//   kTensionLow     cable; value = tension [N], limit = slack alarm [N]
//   kTensionHigh    cable; value = tension [N], limit = trip [N]
//   kCableFailure   cable; reference = recent tension [N], value = tension [N], limit = window [s]
//   kSensorFault    cable
//   kDriveFault     cable (drive); bits = DRIVE_FAULT_* bits
//   kSpeed          source; axis 0 linear [m/s], 1 angular [rad/s]; value, limit
//   kWorkspace      source; axis 0..2 (x, y, z); value [m], limit = violated bound [m],
//                   reference = the other bound [m]
//   kPayload        payload_check; value [kg], limit [kg]; bits = number of active magnets
//   kTdaInfeasible  -
//   kPoseEstimate   value = time invalid [s], limit = tolerance [s]
//   kOther          other; kStopTimeout: limit = window + margin [s]; kNonFiniteInput:
//                   field, cable (-1 if not per cable); kClockBackwards: value/reference = new/last stamp [s]
struct SafetyCause {
  SafetyCauseCode code = SafetyCauseCode::kOther;
  SafetyStopCategory category = SafetyStopCategory::kSto;  // category this cause demanded

  // Subject (which of several instances; part of the cause's identity).
  int cable = -1;  // 0-based cable / drive index; -1 = none (texts say "cable i+1")
  SafetyTopic topic = SafetyTopic::kDriveState;
  SafetyService service = SafetyService::kDrives;
  MotionSource source = MotionSource::kPoseEstimate;
  int axis = 0;
  PayloadCheck payload_check = PayloadCheck::kPayloadLimit;
  OtherReason other = OtherReason::kStartup;
  InputField field = InputField::kMotorSpeed;

  // Values when raised (see the table above).
  double value = 0.0;
  double limit = 0.0;
  double reference = 0.0;
  std::uint32_t bits = 0;
  OperatorName operator_name;

  // The one clock: DriveState cycle and stamp of the update that raised the cause.
  std::uint64_t cycle = 0;
  std::int64_t stamp_ns = 0;    // [ns]
  bool active = true;           // the condition is still present (a reset is refused while true)
  std::uint64_t cleared_cycle = 0;  // last cycle the condition cleared (valid when !active)
  std::int64_t cleared_stamp_ns = 0;  // [ns]
  std::uint32_t occurrences = 1;  // times the condition (re)appeared while listed
  bool acknowledged = false;      // an operator acknowledged the cause (display only)

  // Internal: identity key and evaluation group (set by the state machine).
  std::uint32_t key = 0;
  std::uint8_t group = 0;
};

[[nodiscard]] const char* to_string(SafetyStateKind state);
[[nodiscard]] const char* to_string(SafetyStopCategory category);
[[nodiscard]] const char* to_string(DriveAction action);
[[nodiscard]] const char* to_string(SafetyCauseCode code);  // "TENSION_HIGH" etc. (IDL suffix)
[[nodiscard]] const char* to_string(SafetyTopic topic);     // "DriveCommand" (IDL type name)
[[nodiscard]] const char* to_string(SafetyService service);  // "control" (ServiceStatus.name)

// The cause code of the cell file's stops.rules (cells: over_tension, cable_failure, drive_fault,
// service_lost, slack_cable, workspace_limit, speed_limit, payload_limit, tda_infeasible; added
// here: emergency_stop (informational: the operator stop uses stops.operator_stop),
// deadline_missed, sensor_fault, pose_estimate, internal (never configurable: always STO)).
[[nodiscard]] const char* cell_cause_code(SafetyCauseCode code);
// The subject suffix of a more specific rule "<code>.<subject>", e.g. "deadline_missed.teleop_command",
// "service_lost.gateway"; nullptr when the code has no per-subject rules.
[[nodiscard]] const char* cell_topic_code(SafetyTopic topic);      // "teleop_command"
[[nodiscard]] const char* cell_service_code(SafetyService service);  // "gateway"

// Writes the operator's sentence into `buffer` (NUL-terminated, truncated if too small); returns
// the length written (without the NUL). No allocation. Example:
//   "Cable 3 tension 5120 N is above the trip limit 5000 N".
std::size_t describe(const SafetyCause& cause, std::span<char> buffer);
// Convenience (allocates): the same sentence as a std::string.
[[nodiscard]] std::string describe(const SafetyCause& cause);

}  // namespace cdpr
