#pragma once
// Cable tensions for estimation, from the force sensors or from the motor torques (seed §3):
//   t = (N / r_w) (tau - F_c sgn(qdot) - F_v qdot - I_q qddot)
// (docs/design/model.md "Tensions from motor torques": I_q qddot = tau - (r_w/N) t - F_v qdot - F_c sign(qdot), solved for t).
// sgn is the smoothed sign tanh(qdot / v_s) (v_s = friction_sign_speed; 0 = exact sign) because
// static friction at rest is not observable: at rest the Coulomb term is dropped progressively.
// qddot is the backward difference of qdot between calls.
//
// Filter: the tensions of either source go through a first-order low-pass (low_pass_filter.hpp)
// with cut-off `filter_cutoff` [Hz], default the cell's estimation.filter_cutoff. Its time constant
// 1/(2 pi f_c) (e.g. 80 ms at 2 Hz) is the price of rejecting sensor noise (ROMP: sigma = 5 N) and the
// differentiated qdot; the first sample initialises the filter (no transient from zero).
// Allocation-free per cycle.

#include <optional>

#include "cdpr/estimation/low_pass_filter.hpp"
#include "cdpr/model/cell_model.hpp"

namespace cdpr {

struct TensionEstimatorOptions {
  TensionSource source = TensionSource::kForceSensors;
  double filter_cutoff = 0.0;        // [Hz] first-order low-pass; <= 0: none
  double period = 0.002;             // [s] sample period (1 / control rate)
  double friction_sign_speed = 0.0;  // [rad/s] tanh smoothing of sign(qdot); 0 = exact sign
  bool inertia_compensation = true;  // subtract I_q qddot (torque source)

  // Defaults from the cell: estimation.source, estimation.filter_cutoff, 1 / control.rate,
  // control.friction_sign_speed.
  [[nodiscard]] static TensionEstimatorOptions from_cell(const CellModel& cell);
};

struct TensionEstimatorInput {
  std::optional<CableVector> measured_tensions;  // [N] force sensors (kForceSensors)
  std::optional<CableVector> motor_torques;      // [N·m] measured drive torques (kMotorTorques)
  CableVector motor_speeds = CableVector::Zero();  // [rad/s] qdot (kMotorTorques)
};

struct TensionEstimatorOutput {
  CableVector raw = CableVector::Zero();       // [N] before the low-pass filter
  CableVector filtered = CableVector::Zero();  // [N] after the low-pass filter
  CableVector motor_acceleration = CableVector::Zero();  // [rad/s^2] qddot used (torque source)
};

enum class TensionEstimateStatus {
  kOk,
  kMissingInput,  // the configured source's measurement is absent: output unchanged
};

class TensionEstimator {
 public:
  TensionEstimator(const CellModel& cell, const TensionEstimatorOptions& options);
  explicit TensionEstimator(const CellModel& cell)
      : TensionEstimator(cell, TensionEstimatorOptions::from_cell(cell)) {}

  [[nodiscard]] TensionEstimateStatus update(const TensionEstimatorInput& input,
                                             TensionEstimatorOutput& output);
  // Forget the filter and the previous speed (next sample restarts the filter).
  void reset();

  [[nodiscard]] const TensionEstimatorOptions& options() const { return options_; }

 private:
  TensionEstimatorOptions options_;
  CableVector tension_per_torque_;  // [N/(N·m)] N / r_w
  CableVector coulomb_;             // [N·m]
  CableVector viscous_;             // [N·m·s/rad]
  CableVector inertia_;             // [kg·m^2]
  CableLowPassFilter filter_;
  CableVector previous_speed_ = CableVector::Zero();
  bool has_previous_speed_ = false;
};

[[nodiscard]] const char* to_string(TensionEstimateStatus status);

}  // namespace cdpr
