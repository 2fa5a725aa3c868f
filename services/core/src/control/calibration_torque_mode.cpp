#include "cdpr/control/calibration_torque_mode.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr {

CalibrationTorqueLimits CalibrationTorqueLimits::from_cell(const CellModel& cell) {
  CalibrationTorqueLimits limits;
  double smallest = std::numeric_limits<double>::infinity();
  double largest_rho = 0.0;  // [m/rad]
  for (const DriveParameters& d : cell.drives) {
    smallest = std::min(smallest, cell.tension.max * d.length_per_radian());
    largest_rho = std::max(largest_rho, d.length_per_radian());
  }
  limits.max_torque = std::isfinite(smallest) ? smallest : 0.0;
  constexpr double kEntryCableSpeed = 0.001;  // [m/s]
  constexpr double kGuardCableSpeed = 0.01;   // [m/s]
  if (largest_rho > 0.0) {
    limits.entry_motor_speed = kEntryCableSpeed / largest_rho;
    limits.guard_motor_speed = kGuardCableSpeed / largest_rho;
  }
  return limits;
}

const char* to_string(CalibrationRefusalCode code) {
  switch (code) {
    case CalibrationRefusalCode::kNone: return "none";
    case CalibrationRefusalCode::kNotAtHome: return "the platform is not at the home pose";
    case CalibrationRefusalCode::kMoving: return "the platform or a motor is moving";
    case CalibrationRefusalCode::kSafety: return "safety does not allow motion (or the drives are in STO)";
    case CalibrationRefusalCode::kTorqueLimit: return "a requested torque is outside 0 .. the calibration limit";
    case CalibrationRefusalCode::kMotorSpeed: return "a motor exceeded the guard speed in torque mode";
    case CalibrationRefusalCode::kRequestLost: return "no calibration request within the timeout";
    case CalibrationRefusalCode::kMotionStarted: return "a motion started during the calibration";
  }
  return "unknown";
}

CalibrationTorqueMode::CalibrationTorqueMode(const CalibrationTorqueLimits& limits) : limits_(limits) {}

bool CalibrationTorqueMode::torques_in_range(const CableVector& tau) const {
  for (int i = 0; i < kCableCount; ++i) {
    if (!(tau(i) >= 0.0 && tau(i) <= limits_.max_torque)) return false;
  }
  return true;
}

void CalibrationTorqueMode::refuse(CalibrationRefusalCode code) {
  left_ = state_ == CalibrationModeState::kTorque;
  state_ = CalibrationModeState::kPosition;
  refusal_ = code;
  refused_session_ = session_;
  tau_.setZero();
}

void CalibrationTorqueMode::reset() {
  left_ = false;
  state_ = CalibrationModeState::kPosition;
  tau_.setZero();
}

CalibrationModeState CalibrationTorqueMode::update(double time, const CalibrationTorqueRequest* request,
                                                  const CalibrationCycleState& state) {
  left_ = false;
  if (request != nullptr && request->session != 0) {
    if (request->session != session_) {
      // A new session: ends the previous one (its tool has gone) and asks for an entry.
      if (state_ == CalibrationModeState::kTorque) refuse(CalibrationRefusalCode::kRequestLost);
      session_ = request->session;
      refusal_ = CalibrationRefusalCode::kNone;
      state_ = CalibrationModeState::kPosition;
    }
    if (session_ != refused_session_) {
      last_request_ = time;
      if (!request->active) {
        if (state_ == CalibrationModeState::kTorque) left_ = true;
        state_ = CalibrationModeState::kPosition;
        tau_.setZero();
        refused_session_ = session_;  // ended: a finished session does not start again
        return state_;
      }
      if (!torques_in_range(request->tau)) {
        refuse(CalibrationRefusalCode::kTorqueLimit);
        return state_;
      }
      if (state_ == CalibrationModeState::kTorque) {
        tau_ = request->tau;
      } else {
        pending_tau_ = request->tau;
        if (!state.drives_run) {
          refuse(CalibrationRefusalCode::kSafety);
          return state_;
        }
        if (state.setpoint_moving || !(state.motor_speeds.cwiseAbs().maxCoeff() < limits_.entry_motor_speed)) {
          refuse(CalibrationRefusalCode::kMoving);
          return state_;
        }
        state_ = CalibrationModeState::kCheckHome;
        return state_;
      }
    }
  }
  if (state_ != CalibrationModeState::kTorque) return state_;
  if (!state.drives_run) {
    refuse(CalibrationRefusalCode::kSafety);
  } else if (time - last_request_ > limits_.request_timeout) {
    refuse(CalibrationRefusalCode::kRequestLost);
  } else if (state.setpoint_moving) {
    refuse(CalibrationRefusalCode::kMotionStarted);
  } else if (!(state.motor_speeds.cwiseAbs().maxCoeff() <= limits_.guard_motor_speed)) {
    refuse(CalibrationRefusalCode::kMotorSpeed);
  }
  return state_;
}

CalibrationModeState CalibrationTorqueMode::confirm_home(double time, bool at_home) {
  if (state_ != CalibrationModeState::kCheckHome) return state_;
  if (!at_home) {
    refuse(CalibrationRefusalCode::kNotAtHome);
    return state_;
  }
  state_ = CalibrationModeState::kTorque;
  tau_ = pending_tau_;
  last_request_ = time;
  refusal_ = CalibrationRefusalCode::kNone;
  return state_;
}

}  // namespace cdpr
