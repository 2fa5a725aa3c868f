#pragma once
// Motor friction, model A of the seed (appendix B): tau_f = F_c sign(qdot) + F_v qdot, per motor.

#include "cdpr/model/cell_model.hpp"

namespace cdpr {

// [N·m] friction torque opposing the motion at motor speeds qdot [rad/s], exact sign (sign(0) = 0).
[[nodiscard]] CableVector friction_torque(const CellModel& cell, const CableVector& motor_speeds);

// [N·m] the same with sign(qdot) replaced by tanh(qdot / smoothing_speed) so that a feedforward
// does not chatter at rest; smoothing_speed [rad/s] > 0 (0 falls back to the exact sign).
[[nodiscard]] CableVector smoothed_friction_torque(const CellModel& cell,
                                                   const CableVector& motor_speeds,
                                                   double smoothing_speed);

}  // namespace cdpr
