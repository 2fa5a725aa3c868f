#include "cdpr/control/joint_reference.hpp"

#include <stdexcept>

#include "cdpr/model/winch_kinematics.hpp"

namespace cdpr {

CableVector home_cable_lengths(const CellModel& cell, KinematicModel model) {
  CableGeometry g;
  g.reset(cell);
  const GeometryStatus s = compute_cable_geometry(cell, model, cell.home, g);
  if (s == GeometryStatus::kInsideSheave || s == GeometryStatus::kDegenerate) {
    throw std::invalid_argument("cell " + cell.name + ": home pose: inverse geometric model: " +
                                to_string(s));
  }
  return g.length;
}

GeometryStatus compute_joint_reference(const CellModel& cell, KinematicModel model,
                                       const CableVector& home_lengths, const Pose& pose,
                                       const Twist& twist, CableGeometry& geometry,
                                       JointReference& out) {
  const GeometryStatus s = compute_cable_geometry(cell, model, pose, geometry);
  if (s == GeometryStatus::kInsideSheave || s == GeometryStatus::kDegenerate) {
    return s;
  }
  out.lengths = geometry.length;
  out.angles = motor_angles_from_lengths(cell, geometry.length, home_lengths);
  out.speeds = motor_speeds_from_twist(cell, geometry, twist);
  return s;
}

}  // namespace cdpr
