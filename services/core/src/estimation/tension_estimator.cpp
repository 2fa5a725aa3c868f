#include "cdpr/estimation/tension_estimator.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace cdpr {

TensionEstimatorOptions TensionEstimatorOptions::from_cell(const CellModel& cell) {
  TensionEstimatorOptions o;
  o.source = cell.estimation.source;
  o.filter_cutoff = cell.estimation.filter_cutoff;
  o.period = cell.control.rate > 0.0 ? 1.0 / cell.control.rate : 0.002;
  o.friction_sign_speed = cell.control.friction_sign_speed;
  return o;
}

TensionEstimator::TensionEstimator(const CellModel& cell, const TensionEstimatorOptions& options)
    : options_(options), filter_(options.filter_cutoff, options.period) {
  if (!(options.period > 0.0)) {
    throw std::invalid_argument("tension estimator: period = " + std::to_string(options.period) +
                                " s, expected > 0");
  }
  for (int i = 0; i < kCableCount; ++i) {
    const DriveParameters& d = cell.drives[static_cast<std::size_t>(i)];
    if (!(d.winch_radius > 0.0) || !(d.gear_ratio > 0.0)) {
      throw std::invalid_argument("tension estimator: cable " + std::to_string(i + 1) +
                                  ": winch_radius and gear_ratio must be > 0");
    }
    tension_per_torque_(i) = 1.0 / d.length_per_radian();
    coulomb_(i) = d.coulomb_friction;
    viscous_(i) = d.viscous_friction;
    inertia_(i) = d.inertia;
  }
}

void TensionEstimator::reset() {
  filter_ = CableLowPassFilter(options_.filter_cutoff, options_.period);
  has_previous_speed_ = false;
}

TensionEstimateStatus TensionEstimator::update(const TensionEstimatorInput& input,
                                               TensionEstimatorOutput& output) {
  if (options_.source == TensionSource::kForceSensors) {
    if (!input.measured_tensions) {
      return TensionEstimateStatus::kMissingInput;
    }
    output.raw = *input.measured_tensions;
    output.motor_acceleration.setZero();
  } else {
    if (!input.motor_torques) {
      return TensionEstimateStatus::kMissingInput;
    }
    const CableVector& qdot = input.motor_speeds;
    if (has_previous_speed_ && options_.inertia_compensation) {
      output.motor_acceleration = (qdot - previous_speed_) / options_.period;
    } else {
      output.motor_acceleration.setZero();
    }
    previous_speed_ = qdot;
    has_previous_speed_ = true;
    const double vs = options_.friction_sign_speed;
    for (int i = 0; i < kCableCount; ++i) {
      const double v = qdot(i);
      const double sgn = vs > 0.0 ? std::tanh(v / vs) : (v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0));
      const double tau_load = (*input.motor_torques)(i) - coulomb_(i) * sgn - viscous_(i) * v -
                              inertia_(i) * output.motor_acceleration(i);
      output.raw(i) = tension_per_torque_(i) * tau_load;
    }
  }
  output.filtered = filter_.update(output.raw);
  return TensionEstimateStatus::kOk;
}

const char* to_string(TensionEstimateStatus status) {
  switch (status) {
    case TensionEstimateStatus::kOk: return "ok";
    case TensionEstimateStatus::kMissingInput: return "measurement of the configured source missing";
  }
  return "unknown";
}

}  // namespace cdpr
