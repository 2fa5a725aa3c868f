#include "cdpr/model/friction_model.hpp"

#include <cmath>

namespace cdpr {

CableVector friction_torque(const CellModel& cell, const CableVector& motor_speeds) {
  CableVector tau;
  for (int i = 0; i < kCableCount; ++i) {
    const DriveParameters& d = cell.drives[static_cast<std::size_t>(i)];
    const double v = motor_speeds(i);
    const double sign = v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
    tau(i) = d.coulomb_friction * sign + d.viscous_friction * v;
  }
  return tau;
}

CableVector smoothed_friction_torque(const CellModel& cell, const CableVector& motor_speeds,
                                     double smoothing_speed) {
  if (!(smoothing_speed > 0.0)) {
    return friction_torque(cell, motor_speeds);
  }
  CableVector tau;
  for (int i = 0; i < kCableCount; ++i) {
    const DriveParameters& d = cell.drives[static_cast<std::size_t>(i)];
    const double v = motor_speeds(i);
    tau(i) = d.coulomb_friction * std::tanh(v / smoothing_speed) + d.viscous_friction * v;
  }
  return tau;
}

}  // namespace cdpr
