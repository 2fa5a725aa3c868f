#pragma once
// Desired joint motion from the platform setpoint (docs/design/control.md "Desired joint motion"):
//   l_d = IGM(model, X_d),   q_d = q_home - (N / r_w)(l_d - l_home),   qdot_d = (N / r_w) W^T v_d,
// with the home lengths l_home = IGM(model, cell.home) computed once (winch_kinematics.hpp
// convention: q increases when the winch winds cable in). Allocation-free per cycle.

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cell_model.hpp"

namespace cdpr {

// [m] cable lengths at the cell's home pose with `model`. Throws std::invalid_argument naming the
// cell when the IGM fails there (configuration time).
[[nodiscard]] CableVector home_cable_lengths(const CellModel& cell, KinematicModel model);

struct JointReference {
  CableVector lengths = CableVector::Zero();        // [m] l_d
  CableVector angles = CableVector::Zero();         // [rad] q_d (before any correction)
  CableVector speeds = CableVector::Zero();         // [rad/s] qdot_d
};

// IGM of `pose` into `geometry`, then q_d and qdot_d. On kInsideSheave / kDegenerate `out` is
// left unchanged.
[[nodiscard]] GeometryStatus compute_joint_reference(const CellModel& cell, KinematicModel model,
                                                     const CableVector& home_lengths,
                                                     const Pose& pose, const Twist& twist,
                                                     CableGeometry& geometry, JointReference& out);

}  // namespace cdpr
