#pragma once
// The stop state machine of cdpr-safety (docs/design/architecture.md "Safety chain"), as a pure function of
// its inputs: no DDS, no I/O, no clock of its own, allocation-free update().
//
//   NORMAL --cause (SS1)--> STOPPING --at rest for rest_hold--> STOPPED
//     |                        |  \--STO cause, or window + margin elapsed not at rest--> STOPPED
//     +--cause (STO)---------------------------------------------------------------> STOPPED
//   any --non-finite input / clock backwards--> FAULT (as STOPPED: STO + brakes)
//   STOPPED / FAULT --RESET (every condition cleared, an operator named)--> NORMAL
//
// Causes are latched: a cause stays listed (oldest first, at most kMaxSafetyCauses) until a reset
// is accepted, with `active` telling whether its condition is still present. The category in force
// is the most severe among the listed causes (STO > SS1). A reset is refused while any condition
// is present (the first such cause is named in the output), while an SS1 is still in progress, or
// without an operator name. Acknowledge marks the listed causes as seen (display only): every
// cause is latched, there are no self-clearing warnings in this version.
// The clock is the input's DriveState cycle and stamp; every stamp of the output comes from it.
// The supervisor starts STOPPED with a "startup" cause (restart interlock, IEC 60204-1 9.2.5.4):
// the operator resets once the services are up (options.require_reset_at_startup).
//
// What is supervised, and when:
//  - Operator e-stop (request; category requested or the cell's operator stop). A request is an
//    event: its condition is present in the update it arrives in only. One entry per category
//    (a later STO e-stop escalates an SS1 one); a repeated e-stop of the same category counts as
//    an occurrence of the first entry (whose operator name is kept).
//  - Services (liveliness / FAULT lifecycle): a monitored service not alive, or reporting FAULT.
//    Never seen alive: tolerated for startup_grace after the first update.
//  - Topics: age = input.stamp_ns - topic.last_seen_ns above its deadline, or the middleware
//    reported a missed deadline (topic.deadline_missed; the only way for DriveState itself, whose
//    age is zero by construction). TeleopCommand only while teleop_active, CableTension only on
//    cells with force sensors. Never seen: tolerated for max(deadline, startup_grace).
//  - Tensions (when given): over the trip limit always (also at rest: the brakes hold the load);
//    below the slack alarm only for cables whose drive is enabled, not braked, not in STO, for at
//    least slack_arming_delay: at rest on the brakes a low tension only means the platform rests
//    on something (set down, or an unpowered fully constrained cell relaxing); that is not a
//    hazard and an alarm would also block the reset that is needed to re-tension the cables.
//    A sudden loss (cable_failure_detector.hpp) is a cable failure, reported instead of the
//    slack alarm on that cable. Force-sensor status FAULT: sensor fault; OUT_OF_RANGE at or above
//    the trip limit: over-tension.
//  - Pose estimate (when given): valid -> centre inside the workspace box (+ margin), linear and
//    angular speed by finite difference over speed_window under the safely limited speeds;
//    invalid for longer than pose_invalid_tolerance -> pose-estimate cause.
//  - Setpoint (when given): pose inside the box, twist under the safely limited speeds.
//  - Payload estimate (when valid): total mass over payload_limit (+ tolerance); carried mass
//    (payload_mass) over the capacity of the energized magnets, when at least one is energized.
//  - TDA feasibility (when given, from ControlStatus). Drive faults (every update).
// A condition whose input is absent in an update keeps its previous state (no data is no news).

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>

#include "cdpr/model/cell_model.hpp"
#include "cdpr/model/pose.hpp"
#include "cdpr/model/types.hpp"
#include "cdpr/safety/cable_failure_detector.hpp"
#include "cdpr/safety/safety_cause.hpp"
#include "cdpr/safety/stop_category_table.hpp"

namespace cdpr {

inline constexpr std::size_t kMaxMagnets = 8;  // idl MAX_MAGNETS
inline constexpr std::int64_t kNeverSeen = std::numeric_limits<std::int64_t>::min();

struct SafetyOptions {
  // Topic deadlines [s] (index SafetyTopic). from_cell: DriveState, DriveCommand, PlatformSetpoint,
  // CableTension, ControlStatus 5 cycles (docs/design/architecture.md "Topics and QoS": 10 ms at 500 Hz),
  // PayloadEstimate and PoseEstimate 100 ms, TeleopCommand 200 ms (docs/design/architecture.md "Topics and QoS").
  std::array<double, kSafetyTopicCount> topic_deadline{};
  std::array<bool, kSafetyTopicCount> topic_monitored{};  // from_cell: all; CableTension only
                                                          // with force sensors
  std::array<bool, kSafetyServiceCount> service_monitored{};  // from_cell: all
  double startup_grace = 5.0;           // [s] never-seen topics / services tolerated this long
  bool require_reset_at_startup = true;  // start STOPPED with the "startup" cause

  double slack_arming_delay = 0.5;  // [s] drive powered this long before the slack alarm counts
  CableFailureOptions cable_failure;  // from_cell: CableFailureOptions::from_cell

  double workspace_margin = 0.0;          // [m] tolerance outside the cell's workspace box
  double safely_limited_speed = 0.0;      // [m/s] from_cell: cell.stop.safely_limited_speed
  double safely_limited_angular_speed = 0.0;  // [rad/s] from_cell: 1.2 cell.motion.angular_speed
  double speed_window = 0.02;             // [s] finite-difference span of the estimated speed
  double pose_invalid_tolerance = 0.1;    // [s] invalid pose estimates tolerated this long

  double payload_tolerance = 0.0;  // [kg] added to payload_limit and to the magnet capacity

  // [s] SS1 duration allowed. from_cell: cell.stop.window (fixed window) or, for the
  // time-optimal profile, the stop from safely_limited_speed + a^2/(2j) under (j, a) + a/j.
  double ss1_window = 0.5;
  double ss1_margin = 0.1;         // [s] added to ss1_window before escalating to STO
  // [s] an SS1 stays STOPPING at least this long even when the platform is already at rest
  // (0 = STOPPED as soon as at rest for rest_hold; from_cell: 0). cdpr-safety sets the fixed
  // window here so that the trajectory's constant-jerk ramp always runs to its end. Must be
  // <= ss1_window.
  double ss1_min_time = 0.0;
  double rest_cable_speed = 0.005;  // [m/s] at rest: every cable slower than this ...
  double rest_hold = 0.02;          // [s] ... for this long

  [[nodiscard]] static SafetyOptions from_cell(const CellModel& cell);
};

// DriveState summary (every update).
struct DriveSummary {
  std::array<bool, kCableCount> enabled{};        // power stage enabled
  std::array<bool, kCableCount> brake_engaged{};  // brake holds the motor
  bool sto = true;                                // Safe Torque Off active
  std::array<std::uint32_t, kCableCount> fault_bits{};  // DRIVE_FAULT_* bits, 0 = healthy
  CableVector motor_speed = CableVector::Zero();  // [rad/s] qdot, motor side
};

// idl SensorStatus, same order.
enum class TensionStatus : std::uint8_t { kOk, kAbsent, kOutOfRange, kFault };

struct TensionInput {
  CableVector t = CableVector::Zero();  // [N]
  std::array<TensionStatus, kCableCount> status{};  // kAbsent: not checked
  bool from_sensors = true;  // CableTension (ROMP); false: estimated from torques (ROWC)
};

struct PoseEstimateInput {
  Pose pose;                  // [m], R
  bool valid = false;
  std::int64_t stamp_ns = 0;  // [ns] drive stamp of the cycle the estimate was computed from
};

struct SetpointInput {
  Pose pose;
  Twist twist = Twist::Zero();  // [m/s, rad/s] F_b
};

struct PayloadInput {
  double mass = 0.0;          // [kg] total carried mass (platform + payload)
  double payload_mass = 0.0;  // [kg] mass minus the nominal platform mass
  bool valid = false;
};

struct TopicInput {
  std::int64_t last_seen_ns = kNeverSeen;  // [ns] drive stamp of the latest sample (its own
                                           // stamp, or the DriveState stamp when it arrived)
  bool deadline_missed = false;  // the middleware reported a missed deadline since the last update
};

struct ServiceInput {
  bool alive = false;  // liveliness asserted (ServiceStatus writer alive)
  bool fault = false;  // ServiceStatus.state == LIFECYCLE_FAULT
};

struct EmergencyStopRequest {
  SafetyStopCategory category = SafetyStopCategory::kNone;  // kNone: the cell's operator stop
  OperatorName by;
};
struct ResetRequest {
  OperatorName by;  // mandatory
};
// Requests received since the last update (at most one of each is acted upon).
struct OperatorRequests {
  std::optional<EmergencyStopRequest> emergency_stop;
  std::optional<ResetRequest> reset;
  std::optional<OperatorName> acknowledge;
};

struct SafetyInput {
  std::uint64_t cycle = 0;    // DriveState cycle of the latest drive sample
  std::int64_t stamp_ns = 0;  // [ns] its stamp
  DriveSummary drives;
  std::optional<TensionInput> tensions;          // new sample this update, else absent
  std::optional<PoseEstimateInput> pose_estimate;
  std::optional<SetpointInput> setpoint;
  std::optional<PayloadInput> payload;
  std::array<bool, kMaxMagnets> magnet_on{};     // IoState.magnet_on (cell.magnets order)
  std::array<TopicInput, kSafetyTopicCount> topics{};
  std::array<ServiceInput, kSafetyServiceCount> services{};
  bool teleop_active = false;               // MotionStatus: teleoperation on
  std::optional<bool> tda_feasible;         // ControlStatus.tda_feasible, when received
  OperatorRequests requests;
};

enum class ResetResult : std::uint8_t {
  kNone,                   // no reset requested
  kAccepted,               // causes cleared, state NORMAL
  kNothingToReset,         // no cause listed
  kRefusedCauseActive,     // a condition is still present (reset_blocking_cause)
  kRefusedStopInProgress,  // the SS1 deceleration has not finished
  kRefusedNoOperator,      // no operator named
};
[[nodiscard]] const char* to_string(ResetResult result);

struct SafetyOutput {
  std::uint64_t seq = 0;      // +1 per update
  std::uint64_t cycle = 0;    // input cycle
  std::int64_t stamp_ns = 0;  // [ns] input stamp
  SafetyStateKind state = SafetyStateKind::kStopped;
  SafetyStopCategory stop_category = SafetyStopCategory::kNone;  // in force (NONE when NORMAL)
  DriveAction drive_action = DriveAction::kStoBrake;
  bool latched = false;        // at least one cause listed (a reset is needed)
  bool reset_allowed = false;  // latched, every condition cleared, no SS1 in progress
  std::int64_t stop_started_ns = 0;  // [ns] stamp at which the current stop began
  double stop_time_limit = 0.0;      // [s] SS1 window + margin (escalation deadline)
  bool escalated = false;            // an SS1 was turned into STO (cause or timeout)

  ResetResult reset_result = ResetResult::kNone;  // of a reset requested in this update
  int reset_blocking_cause = -1;     // index in causes of the first cause blocking it, -1 none
  OperatorName last_reset_by;        // the last accepted reset ...
  std::uint64_t last_reset_cycle = 0;
  std::int64_t last_reset_stamp_ns = 0;  // [ns]
  OperatorName last_acknowledge_by;

  std::array<SafetyCause, kMaxSafetyCauses> causes{};  // oldest first
  std::size_t cause_count = 0;
  [[nodiscard]] std::span<const SafetyCause> listed() const { return {causes.data(), cause_count}; }
};

// "Reset refused: <cause> is still present" etc.; no allocation. Returns the length.
std::size_t describe_reset(const SafetyOutput& out, std::span<char> buffer);

enum class [[nodiscard]] SafetyUpdateStatus {
  kOk,
  kInputRejected,  // non-finite values or a clock going backwards: FAULT raised
};

class SafetyStateMachine {
 public:
  // Configuration: throws std::invalid_argument for unknown cause codes in the cell's rules or
  // options out of range. Keeps a reference to `cell` (it must outlive the machine).
  SafetyStateMachine(const CellModel& cell, const SafetyOptions& options);
  explicit SafetyStateMachine(const CellModel& cell)
      : SafetyStateMachine(cell, SafetyOptions::from_cell(cell)) {}

  // One evaluation. Allocation-free.
  SafetyUpdateStatus update(const SafetyInput& in, SafetyOutput& out);

  [[nodiscard]] SafetyStateKind state() const { return state_; }
  [[nodiscard]] const SafetyOptions& options() const { return options_; }
  [[nodiscard]] const StopCategoryTable& categories() const { return table_; }

 private:
  enum Group : std::uint8_t {
    kGroupEvent, kGroupDrives, kGroupTensions, kGroupPose, kGroupPoseValidity, kGroupSetpoint,
    kGroupPayload, kGroupLiveness, kGroupTda, kGroupInternal, kGroupCount
  };
  void raise(SafetyCause cause, std::uint32_t subject, Group group, const SafetyInput& in);
  bool check_finite(const SafetyInput& in);
  void check_liveness(const SafetyInput& in);
  void check_drives(const SafetyInput& in);
  void check_tensions(const SafetyInput& in);
  void check_pose(const SafetyInput& in);
  void check_setpoint(const SafetyInput& in);
  void check_payload(const SafetyInput& in);
  void check_box(const Vec3& p, MotionSource source, const SafetyInput& in);
  void check_speed(double linear, double angular, MotionSource source, const SafetyInput& in);
  [[nodiscard]] bool at_rest(const SafetyInput& in);
  void handle_reset(const SafetyInput& in, SafetyOutput& out);

  const CellModel& cell_;
  SafetyOptions options_;
  StopCategoryTable table_;
  CableFailureDetector cable_failure_;
  CableVector length_per_radian_ = CableVector::Zero();  // [m/rad] r_w / N

  std::array<SafetyCause, kMaxSafetyCauses> causes_{};
  std::size_t count_ = 0;
  std::array<bool, kMaxSafetyCauses> raised_now_{};
  std::array<bool, kGroupCount> evaluated_{};

  SafetyStateKind state_ = SafetyStateKind::kStopped;
  std::uint64_t seq_ = 0;
  bool started_ = false;
  std::uint64_t last_cycle_ = 0;
  std::int64_t last_stamp_ns_ = 0;
  std::int64_t first_stamp_ns_ = 0;
  std::int64_t stop_started_ns_ = 0;
  bool escalated_ = false;
  std::int64_t rest_since_ns_ = kNeverSeen;
  std::array<std::int64_t, kCableCount> powered_since_ns_{};
  std::array<bool, kCableCount> powered_{};
  std::array<bool, kSafetyServiceCount> service_seen_{};
  bool teleop_was_active_ = false;
  std::int64_t teleop_since_ns_ = kNeverSeen;
  // Pose-estimate speed (finite difference against an anchor at least speed_window old).
  bool have_anchor_ = false;
  Pose anchor_pose_;
  std::int64_t anchor_stamp_ns_ = 0;
  std::int64_t last_pose_stamp_ns_ = kNeverSeen;
  std::int64_t pose_invalid_since_ns_ = kNeverSeen;
  double estimated_speed_ = 0.0;          // [m/s]
  double estimated_angular_speed_ = 0.0;  // [rad/s]
  bool have_estimated_speed_ = false;

  OperatorName last_reset_by_;
  std::uint64_t last_reset_cycle_ = 0;
  std::int64_t last_reset_stamp_ns_ = 0;
  OperatorName last_acknowledge_by_;
};

}  // namespace cdpr
