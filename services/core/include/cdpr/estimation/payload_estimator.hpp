#pragma once
// Payload mass and centre of mass from cable tensions (docs/design/model.md "Payload mass and centre of
// mass", seed §3): at low dynamics W t = -w_g = [-m g; -MS x g], so with g = [0, 0, -g0]
//   m = (W t)_z / g0,   MS_y = (W t)_mx / g0,   MS_x = -(W t)_my / g0     (MS = R m s_p, F_b).
// MS_z (the first moment along gravity) is not observable from a static wrench: the centre of
// mass in F_p is solved from the two observed base-frame components and an assumed platform-frame
// height s_p,z = Options::center_of_mass_height (default 0, the height of P).
// W is that of IGM I (model I, points) or IGM II (model II, pulleys) at the given pose (the
// desired pose in real time, or the forward-kinematics pose). On ROMP model I underestimates the
// mass by about 4 % (seed: -4.1 % to -4.5 %), model II is unbiased.
//
// Tension sources: force sensors, or motor torques minus the friction model and the motor inertia
// term, both low-pass filtered (tension_estimator.hpp documents the filter).
// Validity: |pdot| <= max_speed, |pddot| <= max_acceleration (setpoint twist and acceleration,
// linear part), every tension >= min_tension, geometry computed. The dynamics must have been low
// for the memory of the tension filter too: after a cycle above max_speed / max_acceleration the
// estimate stays invalid (same reason) for `dynamics_hold` [s], by default three time constants
// 3 / (2 pi f_c) of the tension low-pass (ROMP, 1 Hz: 0.48 s, 95 % of the inertial forces of the
// motion gone from the filtered tensions). Without it an oscillating platform (the elastic bounce
// after a plate drop: +-7 m/s^2 at 2.6 Hz) would pass the check at every zero of its acceleration.

#include <cstdint>
#include <optional>

#include "cdpr/estimation/tension_estimator.hpp"
#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cell_model.hpp"

namespace cdpr {

enum class PayloadValidity {
  kValid,
  kTooFast,               // platform speed above max_speed
  kTooMuchAcceleration,   // platform acceleration above max_acceleration
  kLowTension,            // a cable below min_tension (see PayloadOutput::low_tension_cables)
  kNoTensions,            // the configured tension source gave nothing (yet)
  kGeometryFailure,       // the IGM failed at the pose
  kSingularOrientation,   // the platform z axis is horizontal: s_p not solvable
};

// The static result of one computation.
struct PayloadResult {
  double mass = 0.0;                    // [kg] m
  Vec3 center_of_mass = Vec3::Zero();   // [m] s_p in F_p relative to P (z = assumed height)
  Vec3 first_moment = Vec3::Zero();     // [kg·m] MS = R m s_p, F_b (z from the assumed height)
  Wrench cable_wrench = Wrench::Zero(); // [N, N·m] W t at P, F_b
};

enum class PayloadComputeStatus { kOk, kGeometryFailure, kSingularOrientation, kNoMass };

// One static computation: W(model, pose) t -> mass and centre of mass. `geometry` is work data.
// center_of_mass_height [m]: assumed s_p,z. Allocation-free.
[[nodiscard]] PayloadComputeStatus compute_payload(const CellModel& cell, KinematicModel model,
                                                   const Pose& pose, const CableVector& tensions,
                                                   CableGeometry& geometry, PayloadResult& result,
                                                   double center_of_mass_height = 0.0);

struct PayloadEstimatorOptions {
  KinematicModel model = KinematicModel::kPulleys;
  TensionEstimatorOptions tensions;       // source and low-pass filter
  double max_speed = 0.0;                 // [m/s] validity; <= 0: not checked
  double max_acceleration = 0.0;          // [m/s^2] validity; <= 0: not checked
  double min_tension = 0.0;               // [N] validity: every cable at least this
  double center_of_mass_height = 0.0;     // [m] assumed s_p,z in F_p
  // [s] invalid for this long after a cycle above max_speed / max_acceleration; < 0: three time
  // constants of the tension filter, 3 / (2 pi tensions.filter_cutoff) (0 without filter); 0: none.
  double dynamics_hold = -1.0;

  // From the cell's estimation settings (model, source, filter_cutoff, max_speed,
  // max_acceleration, min_tension) and control rate.
  [[nodiscard]] static PayloadEstimatorOptions from_cell(const CellModel& cell);
};

struct PayloadInput {
  std::uint64_t cycle = 0;
  Pose pose;                                     // pose at which W is evaluated (F_b)
  Twist twist = Twist::Zero();                   // [m/s, rad/s] for the validity check
  Twist acceleration = Twist::Zero();            // [m/s^2, rad/s^2] for the validity check
  std::optional<CableVector> measured_tensions;  // [N] force sensors
  std::optional<CableVector> motor_torques;      // [N·m] measured drive torques
  CableVector motor_speeds = CableVector::Zero();  // [rad/s] qdot
};

struct PayloadOutput {
  std::uint64_t cycle = 0;
  PayloadResult estimate;                         // from the filtered tensions of this cycle
  PayloadValidity validity = PayloadValidity::kNoTensions;
  CableVector tensions = CableVector::Zero();     // [N] filtered tensions used
  CableVector raw_tensions = CableVector::Zero(); // [N] before filtering
  std::uint32_t low_tension_cables = 0;           // bit i-1: cable i below min_tension
  // Last estimate that was valid (held while the current one is not), and whether there is one.
  PayloadResult last_valid;
  bool has_valid = false;
  [[nodiscard]] bool valid() const { return validity == PayloadValidity::kValid; }
};

class PayloadEstimator {
 public:
  PayloadEstimator(const CellModel& cell, const PayloadEstimatorOptions& options);
  explicit PayloadEstimator(const CellModel& cell)
      : PayloadEstimator(cell, PayloadEstimatorOptions::from_cell(cell)) {}

  // One cycle: tensions (filtered), W at input.pose, mass and centre of mass, validity. Returns
  // the validity of this cycle's estimate. Allocation-free, never throws.
  [[nodiscard]] PayloadValidity update(const PayloadInput& input, PayloadOutput& output);
  void reset();

  [[nodiscard]] const PayloadEstimatorOptions& options() const { return options_; }

 private:
  const CellModel* cell_;  // not owned: must outlive the estimator
  PayloadEstimatorOptions options_;
  TensionEstimator tension_estimator_;
  TensionEstimatorOutput tension_output_;
  CableGeometry geometry_;
  PayloadResult last_valid_;
  bool has_valid_ = false;
  int hold_cycles_ = 0;      // dynamics_hold in cycles of tensions.period
  int hold_remaining_ = 0;   // cycles still held invalid after the last dynamics violation
  PayloadValidity held_reason_ = PayloadValidity::kTooFast;
};

[[nodiscard]] const char* to_string(PayloadValidity validity);

}  // namespace cdpr
