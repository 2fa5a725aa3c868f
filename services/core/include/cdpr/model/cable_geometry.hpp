#pragma once
// Inverse geometric models of the cables (docs/design/model.md "Inverse geometric model II (swivel pulleys)"):
//  - IGM I (points): the cable leaves from the fixed exit point A_i;
//  - IGM II (2-DoF swivel pulleys): the sheave swivels about z_i through A_i and the cable leaves
//    from the tangent point A'_i after wrapping theta_wrap around the groove of radius r_p.
// Both give the cable lengths, the unit directions e_i (from B_i towards the exit or tangent point)
// and the wrench matrix W = [e_i; b_i x e_i]. Inverse kinematics: ldot = -W^T v.

#include <cstdint>

#include "cdpr/model/cell_model.hpp"

namespace cdpr {

// Work data of the inverse geometric model, allocated once and reused every cycle.
// For the pulley model it also keeps the sheave plane of the previous call, used at the swivel
// singularity (cable along the swivel axis).
struct CableGeometry {
  CableVector length = CableVector::Zero();           // [m] l_i, from A_i to B_i along the cable
  CableVector straight_length = CableVector::Zero();  // [m] l_c,i, from A'_i to B_i
  CableVector wrap_angle = CableVector::Zero();       // [rad] theta_wrap,i (0 for points)
  CableVector swivel_angle = CableVector::Zero();     // [rad] sheave plane about z_i (0 for points)
  // [1/m] 1 / effective length of the out-of-plane rotation of e_i: d e_i / d B_i =
  // -(f f^T / l_c + n n^T / rho) with f, n completing e_i; rho = l for points.
  CableVector inverse_swivel_lever = CableVector::Zero();
  CablePoints direction = CablePoints::Zero();        // e_i, unit, F_b
  CablePoints anchor_offset = CablePoints::Zero();    // [m] b_i = R pB_i, F_b
  CablePoints anchor = CablePoints::Zero();           // [m] B_i = p + b_i, F_b
  CablePoints exit = CablePoints::Zero();             // [m] A'_i (pulleys) or A_i (points)
  CablePoints sheave_center = CablePoints::Zero();    // [m] O_i (pulleys)
  CablePoints sheave_axis = CablePoints::Zero();      // x_i, unit: sheave plane direction (pulleys)
  WrenchMatrix W = WrenchMatrix::Zero();              // wrench matrix
  KinematicModel model = KinematicModel::kPoints;     // model of the last call
  std::uint32_t singular_cables = 0;                  // bit i-1: cable i at the swivel singularity

  // Initialises the remembered sheave planes from the pulleys' reference axes.
  void reset(const CellModel& cell);
};

enum class GeometryStatus {
  kOk,
  kSwivelSingular,   // a cable lies on its swivel axis; its previous sheave plane was kept
  kInsideSheave,     // an anchor is within the sheave radius of the sheave centre: no tangent
  kDegenerate,       // a cable has zero length
};

// IGM of `model` at `pose`: fills every field of `geometry`. Allocation-free.
[[nodiscard]] GeometryStatus compute_cable_geometry(const CellModel& cell, KinematicModel model,
                                                    const Pose& pose, CableGeometry& geometry);

// Cable speeds ldot = -W^T v [m/s] for the twist v of P.
[[nodiscard]] CableVector cable_speeds(const CableGeometry& geometry, const Twist& twist);

[[nodiscard]] const char* to_string(GeometryStatus status);

}  // namespace cdpr
