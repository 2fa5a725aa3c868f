#include "cdpr/estimation/payload_estimator.hpp"

#include <cmath>
#include <numbers>

namespace cdpr {

PayloadComputeStatus compute_payload(const CellModel& cell, KinematicModel model, const Pose& pose,
                                     const CableVector& tensions, CableGeometry& geometry,
                                     PayloadResult& result, double center_of_mass_height) {
  const GeometryStatus gs = compute_cable_geometry(cell, model, pose, geometry);
  if (gs == GeometryStatus::kInsideSheave || gs == GeometryStatus::kDegenerate) {
    return PayloadComputeStatus::kGeometryFailure;
  }
  const double g0 = -CellModel::gravity().z();  // [m/s^2] > 0
  result.cable_wrench.noalias() = geometry.W * tensions;
  const Wrench& w = result.cable_wrench;
  result.mass = w(2) / g0;
  if (!(std::abs(result.mass) > 1e-9)) {
    result.center_of_mass.setZero();
    result.first_moment.setZero();
    return PayloadComputeStatus::kNoMass;
  }
  // Observed: MS_x, MS_y (F_b). Solve R s = MS/m on rows x, y with s_z = assumed height.
  const double msx = -w(4) / g0;
  const double msy = w(3) / g0;
  const Mat3& R = pose.rotation;
  Mat3 A;
  A.row(0) = R.row(0);
  A.row(1) = R.row(1);
  A.row(2) = Vec3::UnitZ().transpose();
  const Vec3 rhs(msx / result.mass, msy / result.mass, center_of_mass_height);
  // The system is singular when R's z column is horizontal (|R_zz| = 0): det A = R(2,2).
  if (!(std::abs(R(2, 2)) > 1e-6)) {
    return PayloadComputeStatus::kSingularOrientation;
  }
  result.center_of_mass = A.partialPivLu().solve(rhs);
  result.first_moment = result.mass * (R * result.center_of_mass);
  return PayloadComputeStatus::kOk;
}

PayloadEstimatorOptions PayloadEstimatorOptions::from_cell(const CellModel& cell) {
  PayloadEstimatorOptions o;
  o.model = cell.estimation.model;
  o.tensions = TensionEstimatorOptions::from_cell(cell);
  o.max_speed = cell.estimation.max_speed;
  o.max_acceleration = cell.estimation.max_acceleration;
  o.min_tension = cell.estimation.min_tension;
  return o;
}

PayloadEstimator::PayloadEstimator(const CellModel& cell, const PayloadEstimatorOptions& options)
    : cell_(&cell), options_(options), tension_estimator_(cell, options.tensions) {
  geometry_.reset(cell);
  double hold = options.dynamics_hold;  // [s]
  if (hold < 0.0) {
    hold = options.tensions.filter_cutoff > 0.0 ? 3.0 / (2.0 * std::numbers::pi * options.tensions.filter_cutoff) : 0.0;
  }
  hold_cycles_ = options.tensions.period > 0.0 ? static_cast<int>(std::ceil(hold / options.tensions.period - 1e-9)) : 0;
}

void PayloadEstimator::reset() {
  tension_estimator_.reset();
  geometry_.reset(*cell_);
  has_valid_ = false;
  hold_remaining_ = 0;
}

PayloadValidity PayloadEstimator::update(const PayloadInput& input, PayloadOutput& output) {
  output.cycle = input.cycle;
  TensionEstimatorInput ti;
  ti.measured_tensions = input.measured_tensions;
  ti.motor_torques = input.motor_torques;
  ti.motor_speeds = input.motor_speeds;

  auto finish = [&](PayloadValidity v) {
    output.validity = v;
    if (v == PayloadValidity::kValid) {
      last_valid_ = output.estimate;
      has_valid_ = true;
    }
    output.last_valid = last_valid_;
    output.has_valid = has_valid_;
    return v;
  };

  if (tension_estimator_.update(ti, tension_output_) != TensionEstimateStatus::kOk) {
    return finish(PayloadValidity::kNoTensions);
  }
  output.raw_tensions = tension_output_.raw;
  output.tensions = tension_output_.filtered;

  const PayloadComputeStatus cs =
      compute_payload(*cell_, options_.model, input.pose, output.tensions, geometry_,
                      output.estimate, options_.center_of_mass_height);

  // Dynamics of this cycle, and the hold after the last violation.
  const bool too_fast = options_.max_speed > 0.0 && input.twist.head<3>().norm() > options_.max_speed;
  const bool too_much_acceleration =
      options_.max_acceleration > 0.0 && input.acceleration.head<3>().norm() > options_.max_acceleration;
  bool held = false;
  if (too_fast || too_much_acceleration) {
    hold_remaining_ = hold_cycles_;
    held_reason_ = too_fast ? PayloadValidity::kTooFast : PayloadValidity::kTooMuchAcceleration;
  } else if (hold_remaining_ > 0) {
    --hold_remaining_;
    held = true;
  }

  output.low_tension_cables = 0;
  for (int i = 0; i < kCableCount; ++i) {
    if (output.tensions(i) < options_.min_tension) output.low_tension_cables |= (1u << i);
  }

  if (cs == PayloadComputeStatus::kGeometryFailure) return finish(PayloadValidity::kGeometryFailure);
  if (cs == PayloadComputeStatus::kSingularOrientation) {
    return finish(PayloadValidity::kSingularOrientation);
  }
  if (output.low_tension_cables != 0 || cs == PayloadComputeStatus::kNoMass) {
    return finish(PayloadValidity::kLowTension);
  }
  if (too_fast) return finish(PayloadValidity::kTooFast);
  if (too_much_acceleration) return finish(PayloadValidity::kTooMuchAcceleration);
  if (held) return finish(held_reason_);
  return finish(PayloadValidity::kValid);
}

const char* to_string(PayloadValidity v) {
  switch (v) {
    case PayloadValidity::kValid: return "valid";
    case PayloadValidity::kTooFast: return "platform too fast";
    case PayloadValidity::kTooMuchAcceleration: return "platform acceleration too high";
    case PayloadValidity::kLowTension: return "cable tension too low";
    case PayloadValidity::kNoTensions: return "no tension measurement";
    case PayloadValidity::kGeometryFailure: return "inverse geometric model failed";
    case PayloadValidity::kSingularOrientation: return "platform z axis horizontal";
  }
  return "unknown";
}

}  // namespace cdpr
