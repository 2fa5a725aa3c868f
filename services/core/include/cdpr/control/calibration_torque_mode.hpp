#pragma once
// Control's guard of the direct-torque mode of the guided manual calibration (docs/design/calibration.md "Manual calibration",
// idl/dds/control.idl CalibrationTorque): when a maintainer tool's torque request may drive the
// motors instead of the control law, and when control must return to position control.
//
// Entry (a request with active = true of a new session): the drives run (safety allows motion),
// every motor is slower than entry_motor_speed, the setpoint does not move, every requested torque
// is in [0, max_torque], and the platform is at the home pose (the caller's forward kinematics,
// asked for once per session through kCheckHome). A refused session stays refused (the reason is
// reported); the tool starts a new session to try again.
// In torque mode the torques of the latest request are applied; control leaves it (back to
// position control at the measured pose) on active = false, when no request came within
// request_timeout, when safety stops the drives, when a motor exceeds guard_motor_speed, when the
// setpoint moves (a motion was started: motion wins), or on a torque outside the range.
// Allocation-free; times in seconds (cdpr-control: CLOCK_MONOTONIC, the tool's clock).

#include <cstdint>

#include "cdpr/model/cell_model.hpp"
#include "cdpr/model/types.hpp"

namespace cdpr {

struct CalibrationTorqueLimits {
  double max_torque = 0.0;                   // [N·m] largest requested torque (default: t_max r_w / N)
  double home_position_tolerance = 0.02;     // [m] distance of P from the home position
  double home_orientation_tolerance = 0.035; // [rad] rotation from the home orientation (2 deg)
  double entry_motor_speed = 0.5;            // [rad/s] every motor slower to enter (default: 1 mm/s
                                             // of cable; a held platform trembles by less)
  double guard_motor_speed = 6.0;            // [rad/s] any motor faster in torque mode: leave it
                                             // (default: a cable speed of 0.01 m/s: a platform
                                             // that is not on its stops falls, or a cable slips;
                                             // letting a supported platform down pays out less.
                                             // ROMP without stops: caught after 7.7 mm of fall)
  double request_timeout = 0.2;              // [s] CALIBRATION_TORQUE_TIMEOUT_MS
  // max_torque = the smallest drive torque that holds the cell's planning maximum tension;
  // entry_motor_speed = 1 mm/s and guard_motor_speed = 0.01 m/s of cable on the drive with the
  // largest r_w / N.
  [[nodiscard]] static CalibrationTorqueLimits from_cell(const CellModel& cell);
};

struct CalibrationTorqueRequest {
  std::uint32_t session = 0;  // non-zero
  bool active = false;
  CableVector tau = CableVector::Zero();  // [N·m]
};

// The cycle's state as control sees it.
struct CalibrationCycleState {
  bool drives_run = false;       // safety allows motion and the drives are not in STO
  CableVector motor_speeds = CableVector::Zero();  // [rad/s]
  bool setpoint_moving = false;  // the fresh setpoint has a non-zero twist or left its pose
};

enum class CalibrationModeState {
  kPosition,    // the control law drives the torques
  kCheckHome,   // an entry waits for the caller's home check (confirm_home)
  kTorque,      // torque() drives the motors
};

// Mirrors idl CalibrationRefusal 1:1 in the same order.
enum class CalibrationRefusalCode : std::uint8_t {
  kNone,
  kNotAtHome,
  kMoving,
  kSafety,
  kTorqueLimit,
  kMotorSpeed,
  kRequestLost,
  kMotionStarted,
};
[[nodiscard]] const char* to_string(CalibrationRefusalCode code);

class CalibrationTorqueMode {
 public:
  explicit CalibrationTorqueMode(const CalibrationTorqueLimits& limits);

  // One control cycle at `time` with the request received in it (nullptr: none).
  CalibrationModeState update(double time, const CalibrationTorqueRequest* request,
                              const CalibrationCycleState& state);
  // Answer to kCheckHome: the platform is (or is not) within the home tolerances.
  CalibrationModeState confirm_home(double time, bool at_home);
  // Drops torque mode without a reason (STO, restart); the session stays known.
  void reset();

  [[nodiscard]] CalibrationModeState state() const { return state_; }
  [[nodiscard]] const CableVector& torque() const { return tau_; }  // [N·m] valid in kTorque
  [[nodiscard]] std::uint32_t session() const { return session_; }
  [[nodiscard]] CalibrationRefusalCode refusal() const { return refusal_; }
  // True in the cycle torque mode ended: the caller restarts position control from the
  // measured state.
  [[nodiscard]] bool left_torque_mode() const { return left_; }
  [[nodiscard]] const CalibrationTorqueLimits& limits() const { return limits_; }

 private:
  [[nodiscard]] bool torques_in_range(const CableVector& tau) const;
  void refuse(CalibrationRefusalCode code);

  CalibrationTorqueLimits limits_;
  CalibrationModeState state_ = CalibrationModeState::kPosition;
  CalibrationRefusalCode refusal_ = CalibrationRefusalCode::kNone;
  std::uint32_t session_ = 0;
  std::uint32_t refused_session_ = 0;
  double last_request_ = 0.0;  // [s]
  CableVector tau_ = CableVector::Zero();
  CableVector pending_tau_ = CableVector::Zero();
  bool left_ = false;
};

}  // namespace cdpr
