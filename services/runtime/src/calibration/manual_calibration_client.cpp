#include "cdpr/runtime/calibration/manual_calibration_client.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <stdexcept>

#include "cdpr/control/calibration_torque_mode.hpp"
#include "cdpr/model/winch_kinematics.hpp"

namespace cdpr::runtime {
namespace {

constexpr double kTakeOverTimeout = 0.5;  // [s] for control to report torque mode

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

calibration::ManualCalibrationOptions options_for(double torque) {
  calibration::ManualCalibrationOptions o;
  o.pretension_torque = torque;
  return o;
}

}  // namespace

std::uint32_t ManualCalibrationClient::new_session() {
  const auto now = static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  const auto id = static_cast<std::uint32_t>(now ^ (now >> 32) ^ (static_cast<std::uint64_t>(::getpid()) << 16));
  return id == 0 ? 1 : id;
}

ManualCalibrationClient::ManualCalibrationClient(const CellModel& cell, double torque, std::uint32_t session)
    : cell_(cell), rho_(length_per_radian(cell)), session_(session), procedure_(cell.name, options_for(torque)) {
  const double limit = CalibrationTorqueLimits::from_cell(cell).max_torque;
  if (!(torque > 0.0 && torque <= limit)) {
    throw std::invalid_argument("--torque " + num(torque) + " N·m: expected > 0 and <= " + num(limit) +
                                " N·m (the torque of the cell's maximum tension " + num(cell.tension.max) + " N)");
  }
  if (session_ == 0) throw std::invalid_argument("calibration session 0: expected a non-zero id");
  request_.session = session_;
}

void ManualCalibrationClient::fail(std::string why) {
  failure_ = std::move(why);
  finished_ = true;
}

const cdpr_CalibrationTorque& ManualCalibrationClient::update(double now, const cdpr_DriveState& drive,
                                                               const cdpr_CableTension* tension,
                                                               const cdpr_ControlStatus& status, bool abort) {
  if (start_ < 0.0) {
    start_ = now;
    last_now_ = now;
  }
  const double t = now - start_;
  procedure_time_ += std::clamp(now - last_now_, 0.0, kMaxProcedureStep);
  last_now_ = std::max(last_now_, now);
  if (!finished_) {
    in_.time = procedure_time_;
    in_.home_confirmed = true;
    in_.abort = abort;
    for (int i = 0; i < kCableCount; ++i) {
      in_.motor_angles(i) = drive.q[i];
      in_.motor_speeds(i) = drive.qdot[i];
      in_.tensions(i) = tension != nullptr ? tension->t[i] : drive.torque_measured[i] / rho_(i);
      in_.applied_torques(i) = status.tau[i];
    }
    const calibration::ManualCalibrationStep step = procedure_.update(in_, out_);
    if (step == calibration::ManualCalibrationStep::kDone) {
      finished_ = true;
    } else if (step == calibration::ManualCalibrationStep::kAborted) {
      fail(std::string("aborted: ") + calibration::to_string(procedure_.fault()));
    } else if (status.calibration_session == session_ &&
               status.calibration_refusal != cdpr_CALIBRATION_REFUSAL_NONE) {
      fail(std::string("control refused the calibration torque: ") +
           to_string(static_cast<CalibrationRefusalCode>(status.calibration_refusal)));
    } else if (status.calibration_session == session_ && status.mode == cdpr_CONTROL_MODE_CALIBRATION_TORQUE) {
      taken_over_ = true;
    } else if (taken_over_) {
      fail("cdpr-control left the calibration torque mode");
    } else if (t > kTakeOverTimeout) {
      fail("cdpr-control did not take over the calibration torque within 0.5 s");
    }
    if (!finished_ && drive.sto) fail("the drives went into safe torque off");
  }
  request_.counter = ++counter_;
  request_.active = !finished_ && out_.torque_enabled;
  for (int i = 0; i < kCableCount; ++i) request_.tau[i] = request_.active ? out_.torque_command(i) : 0.0;
  return request_;
}

cdpr_CalibrationTorque ManualCalibrationClient::release() {
  cdpr_CalibrationTorque r = request_;
  r.counter = ++counter_;
  r.active = false;
  for (double& tau : r.tau) tau = 0.0;
  return r;
}

}  // namespace cdpr::runtime
