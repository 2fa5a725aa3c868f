#pragma once
// Static equilibrium of the simulated cell: the unstrained cable lengths and motor angles for which
// the platform carrying a given body is at rest at a given pose with given cable tensions, and
// the winch reference that maps motor angles to unstrained lengths.
//
// Winch reference (the plant's definition of the encoder zero): at q = q_home the unstrained
// lengths are s_home, those that give the calibration tensions at the home pose,
//   s_home,i = E S (L_WA,i + l_i(home)) / (E S + t_cal,i),
// and winding in shortens the cable: s_i = s_home,i - (r_w/N)_i (q_i - q_home,i).
// Configuration code: these functions may be called before a run, not inside the control cycle.

#include <array>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cell_model.hpp"

namespace cdpr {

// [m] unstrained lengths s_home at the home motor angles (see above). Throws std::invalid_argument
// when the IGM fails at the home pose.
[[nodiscard]] CableVector home_unstrained_lengths(const CellModel& cell, KinematicModel model);

// [rad] motor angles q_i = q_home,i - (s_i - s_home,i) / (r_w/N)_i for unstrained lengths s [m].
[[nodiscard]] CableVector motor_angles_from_unstrained(const CellModel& cell,
                                                       const CableVector& unstrained,
                                                       const CableVector& home_unstrained);

enum class EquilibriumStatus {
  kOk,
  kNotBalanced,      // W t + w_g + w_e differs from zero by more than the tolerance: the platform
                     // would move (the state is filled all the same)
  kNegativeTension,  // a tension is negative: a cable cannot push
  kGeometryError,    // the IGM failed at the pose
};

[[nodiscard]] const char* to_string(EquilibriumStatus status);

struct EquilibriumState {
  Pose pose;                                           // the requested (or found) pose
  CableVector length = CableVector::Zero();            // [m] l_i, A_i to B_i along the cable
  CableVector tension = CableVector::Zero();           // [N] the requested tensions
  CableVector unstrained_length = CableVector::Zero(); // [m] s_i winch to anchor
  CableVector motor_angles = CableVector::Zero();      // [rad] q_i that give s_i
  CableVector holding_torque = CableVector::Zero();    // [N·m] (r_w/N) t: static motor torques
  Wrench residual = Wrench::Zero();                    // [N, N·m] W t + w_g + w_e
};

struct EquilibriumOptions {
  Wrench external = Wrench::Zero();  // [N, N·m] w_e at P, F_b (e.g. the water jet reaction)
  double force_tolerance = 1e-6;     // [N] |residual force| accepted as balanced
  double moment_tolerance = 1e-6;    // [N·m] |residual moment| accepted as balanced
};

// The state in which `body` (platform + everything it carries, F_p) is at rest at `pose` with the
// cable tensions `tensions` [N] (e.g. from a tension distribution): l(pose) by the IGM `model`,
// s = E S (L_WA + l) / (E S + t), q from s. Fills `out` in every case but kGeometryError.
[[nodiscard]] EquilibriumStatus equilibrium(const CellModel& cell, KinematicModel model,
                                            const Pose& pose, const MassProperties& body,
                                            const CableVector& tensions, EquilibriumState& out,
                                            const EquilibriumOptions& options = {});

// [rad] the motor angles of rigid cables at `pose`: l(pose) by the IGM `model` mapped to motor
// angles from the home lengths and home motor angles (motor_angles_from_lengths), i.e. what a
// controller without elastic compensation commands for that pose.
[[nodiscard]] CableVector rigid_motor_angles(const CellModel& cell, KinematicModel model, const Pose& pose);

struct MotorEquilibriumOptions {
  Wrench external = Wrench::Zero();  // [N, N·m] w_e at P, F_b
  double force_tolerance = 1e-6;     // [N] |residual force| accepted as balanced
  double moment_tolerance = 1e-6;    // [N·m] |residual moment| accepted as balanced
  int max_iterations = 60;
  // Pose coordinates [p (3); rotation vector (3)] the iteration moves. The others keep the guess's
  // values and their residual components are what a support (a plate under the magnets) carries.
  std::array<bool, 6> free{true, true, true, true, true, true};
};

// The pose at which `body` rests on the elastic cables when the motors stand at `motor_angles`
// [rad] (unstrained lengths from the plant's winch reference, tensions t = max(0, E S (g - s)/s)):
// Newton's method on W(X) t(X) + w_g + w_e = 0 from `guess`, with a central finite-difference
// Jacobian and a backtracking step. Fills `out` (pose, lengths, tensions, unstrained lengths,
// motor angles = `motor_angles`, holding torques, residual) in every case but kGeometryError;
// kNotBalanced if the iterations did not reach the tolerances (on the free coordinates),
// kNegativeTension if a cable is slack at the solution. Configuration code.
[[nodiscard]] EquilibriumStatus equilibrium_at_motor_angles(const CellModel& cell, KinematicModel model,
                                                            const CableVector& motor_angles,
                                                            const MassProperties& body, const Pose& guess,
                                                            EquilibriumState& out,
                                                            const MotorEquilibriumOptions& options = {});

// A simple tension distribution for setting up equilibria (not the control TDA): the tensions
// closest to `reference` [N] in the 2-norm that balance gravity of `body` and `external` at the
// geometry `geometry`: t = t_ref + W^+ (-w_g - w_e - W t_ref). Returns kNegativeTension if one
// of them is negative (the result is still written), kOk otherwise.
[[nodiscard]] EquilibriumStatus minimum_norm_tensions(const CableGeometry& geometry,
                                                      const Pose& pose, const MassProperties& body,
                                                      const CableVector& reference,
                                                      CableVector& tensions,
                                                      const Wrench& external = Wrench::Zero());

}  // namespace cdpr
