#pragma once
// Cable tensions from the drives, for the supervision of cells without force sensors (ROWC): the
// motor model (docs/design/model.md "Tensions from motor torques"), I_q qddot = tau - (r_w/N) t - F_v qdot - F_c sign(qdot), solved for
// the cable tension,
//     t_i = (N / r_w)_i (tau_i - F_c,i s(qdot_i) - F_v,i qdot_i - I_q,i qddot_i),
// with tau the measured drive torque (DriveState.torque_measured: the torque applied over the
// period ending at the sample), qdot the motor speed at the sample, qddot the backward difference
// of qdot between two samples (the mean acceleration over the same period) and
// s(v) = tanh(v / v_s), v_s = cell.control.friction_sign_speed (the control compensates friction
// with the same smoothing; at rest static friction is not observable and the Coulomb term fades).
//
// Why not t = tau N / r_w: the control's torque carries its friction compensation (ROWC: F_c N /
// r_w = 6.25 N of cable tension, so a paying-out cable held at t_min + 6.25 N reads 4 N, under the
// slack alarm of 5 N), and a step of the commanded torque (the water jet switched off at a stop,
// a step of the tension distribution) first accelerates the motor inertia while the cable tension
// follows within tens of ms: tau N / r_w falls at once and reads as a sudden tension loss (a
// false cable failure). Conversely a real break leaves tau unchanged at first while the unloaded
// motor accelerates: only the inertia term shows it.
//
// update() needs two samples for qddot: the first sample after construction / reset(), and a
// sample more than max_gap after the previous one (skipped DriveStates), give kNoAcceleration
// and no tensions (the supervision treats that update as "no tension sample"). Allocation-free.

#include <cstdint>

#include "cdpr/model/cell_model.hpp"
#include "cdpr/model/types.hpp"

namespace cdpr {

struct MotorTensionOptions {
  double friction_sign_speed = 0.0;  // [rad/s] v_s of s(v) = tanh(v / v_s); 0 = exact sign
  double max_gap = 0.0;              // [s] longest sample interval for qddot; from_cell: 3 periods
  [[nodiscard]] static MotorTensionOptions from_cell(const CellModel& cell);
};

enum class [[nodiscard]] MotorTensionStatus {
  kOk,              // tensions computed
  kNoAcceleration,  // first sample, gap longer than max_gap or stamp not increasing: no tensions
};

class MotorTensionEstimator {
 public:
  // Throws std::invalid_argument for a drive without winch radius / gear ratio or options out
  // of range (configuration code).
  MotorTensionEstimator(const CellModel& cell, const MotorTensionOptions& options);
  explicit MotorTensionEstimator(const CellModel& cell)
      : MotorTensionEstimator(cell, MotorTensionOptions::from_cell(cell)) {}

  void reset() { has_previous_ = false; }
  // One drive sample: stamp [ns], measured torques [N·m], motor speeds [rad/s] -> tensions [N].
  MotorTensionStatus update(std::int64_t stamp_ns, const CableVector& torque, const CableVector& qdot,
                            CableVector& tension);
  // The motor acceleration used by the last kOk update [rad/s^2].
  [[nodiscard]] const CableVector& acceleration() const { return acceleration_; }

 private:
  MotorTensionOptions options_;
  std::int64_t max_gap_ns_ = 0;
  CableVector tension_per_torque_ = CableVector::Zero();  // [N/(N·m)] N / r_w
  CableVector coulomb_ = CableVector::Zero();             // [N·m]
  CableVector viscous_ = CableVector::Zero();             // [N·m·s/rad]
  CableVector inertia_ = CableVector::Zero();             // [kg·m^2]
  CableVector previous_qdot_ = CableVector::Zero();       // [rad/s]
  CableVector acceleration_ = CableVector::Zero();        // [rad/s^2]
  std::int64_t previous_stamp_ns_ = 0;
  bool has_previous_ = false;
};

}  // namespace cdpr
