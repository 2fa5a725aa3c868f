#include "cdpr/model/winch_kinematics.hpp"

namespace cdpr {

CableVector length_per_radian(const CellModel& cell) {
  CableVector ratio;
  for (int i = 0; i < kCableCount; ++i) {
    ratio(i) = cell.drives[static_cast<std::size_t>(i)].length_per_radian();
  }
  return ratio;
}

CableVector motor_angles_from_lengths(const CellModel& cell, const CableVector& lengths,
                                      const CableVector& home_lengths) {
  return cell.home_motor_angles -
         (lengths - home_lengths).cwiseQuotient(length_per_radian(cell));
}

CableVector lengths_from_motor_angles(const CellModel& cell, const CableVector& motor_angles,
                                      const CableVector& home_lengths) {
  return home_lengths -
         length_per_radian(cell).cwiseProduct(motor_angles - cell.home_motor_angles);
}

CableVector motor_speeds_from_twist(const CellModel& cell, const CableGeometry& geometry,
                                    const Twist& twist) {
  return (geometry.W.transpose() * twist).cwiseQuotient(length_per_radian(cell));
}

CableVector torques_from_tensions(const CellModel& cell, const CableVector& tensions) {
  return length_per_radian(cell).cwiseProduct(tensions);
}

CableVector tensions_from_torques(const CellModel& cell, const CableVector& torques) {
  return torques.cwiseQuotient(length_per_radian(cell));
}

}  // namespace cdpr
