#include "cdpr/safety/motor_tension_estimator.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace cdpr {

MotorTensionOptions MotorTensionOptions::from_cell(const CellModel& cell) {
  MotorTensionOptions o;
  o.friction_sign_speed = cell.control.friction_sign_speed;
  o.max_gap = cell.control.rate > 0.0 ? 3.0 / cell.control.rate : 0.006;
  return o;
}

MotorTensionEstimator::MotorTensionEstimator(const CellModel& cell, const MotorTensionOptions& options)
    : options_(options) {
  if (!(options.friction_sign_speed >= 0.0)) {
    throw std::invalid_argument("motor tension estimator: friction_sign_speed = " +
                                std::to_string(options.friction_sign_speed) + " rad/s, expected >= 0");
  }
  if (!(options.max_gap > 0.0)) {
    throw std::invalid_argument("motor tension estimator: max_gap = " + std::to_string(options.max_gap) +
                                " s, expected > 0");
  }
  max_gap_ns_ = static_cast<std::int64_t>(std::llround(options.max_gap * 1e9));
  for (int i = 0; i < kCableCount; ++i) {
    const DriveParameters& d = cell.drives[static_cast<std::size_t>(i)];
    if (!(d.winch_radius > 0.0) || !(d.gear_ratio > 0.0)) {
      throw std::invalid_argument("cell " + cell.name + ": motor tension estimator: drive " + std::to_string(i + 1) +
                                  ": winch_radius = " + std::to_string(d.winch_radius) +
                                  " m and gear_ratio = " + std::to_string(d.gear_ratio) + ", expected > 0");
    }
    tension_per_torque_(i) = 1.0 / d.length_per_radian();
    coulomb_(i) = d.coulomb_friction;
    viscous_(i) = d.viscous_friction;
    inertia_(i) = d.inertia;
  }
}

MotorTensionStatus MotorTensionEstimator::update(std::int64_t stamp_ns, const CableVector& torque,
                                                 const CableVector& qdot, CableVector& tension) {
  const bool usable = has_previous_ && stamp_ns > previous_stamp_ns_ && stamp_ns - previous_stamp_ns_ <= max_gap_ns_;
  if (usable) {
    const double dt = static_cast<double>(stamp_ns - previous_stamp_ns_) * 1e-9;  // [s]
    acceleration_ = (qdot - previous_qdot_) / dt;
  }
  if (!has_previous_ || stamp_ns > previous_stamp_ns_) {
    previous_qdot_ = qdot;
    previous_stamp_ns_ = stamp_ns;
    has_previous_ = true;
  }
  if (!usable) {
    return MotorTensionStatus::kNoAcceleration;
  }
  const double vs = options_.friction_sign_speed;
  for (int i = 0; i < kCableCount; ++i) {
    const double v = qdot(i);
    const double s = vs > 0.0 ? std::tanh(v / vs) : (v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0));
    const double load = torque(i) - coulomb_(i) * s - viscous_(i) * v - inertia_(i) * acceleration_(i);  // [N·m]
    tension(i) = tension_per_torque_(i) * load;
  }
  return MotorTensionStatus::kOk;
}

}  // namespace cdpr
