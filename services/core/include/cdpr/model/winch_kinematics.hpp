#pragma once
// Motors, gearboxes and winches (docs/design/model.md "Motors, winches, cables"): the motor angle q_i
// increases when the winch winds cable in,
//   l_i = l_i,home - (r_w / N) (q_i - q_i,home),   qdot = (N / r_w) W^T v,   tau_i = (r_w / N) t_i.

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cell_model.hpp"

namespace cdpr {

// [m/rad] r_w / N of every drive.
[[nodiscard]] CableVector length_per_radian(const CellModel& cell);

// [rad] motor angles for cable lengths, relative to the home lengths and home motor angles.
[[nodiscard]] CableVector motor_angles_from_lengths(const CellModel& cell, const CableVector& lengths,
                                                    const CableVector& home_lengths);
// [m] cable lengths for motor angles [rad].
[[nodiscard]] CableVector lengths_from_motor_angles(const CellModel& cell,
                                                    const CableVector& motor_angles,
                                                    const CableVector& home_lengths);
// [rad/s] motor speeds for a platform twist: (N / r_w) W^T v.
[[nodiscard]] CableVector motor_speeds_from_twist(const CellModel& cell,
                                                  const CableGeometry& geometry,
                                                  const Twist& twist);
// [N·m] static motor torque that holds the cable tension t [N]: (r_w / N) t.
[[nodiscard]] CableVector torques_from_tensions(const CellModel& cell, const CableVector& tensions);
// [N] cable tension held by a static motor torque [N·m]: (N / r_w) tau.
[[nodiscard]] CableVector tensions_from_torques(const CellModel& cell, const CableVector& torques);

}  // namespace cdpr
